#include <gtest/gtest.h>

#include <random>

#include <cmath>

#include "common/plane_geometry.h"

namespace percas::annotators {
namespace {

TEST(PlaneFrame, MapsToUVHeightAndBack) {
  // The plane y = 0.4 with its normal towards a camera at the origin (-y).
  const PlaneFrame frame(Eigen::Vector4f(0, -1, 0, 0.4f));
  const Eigen::Vector3f p(0.3f, 0.3f, 1.2f);  // 0.1 m above the plane, towards the camera
  const Eigen::Vector3f q = frame.ToPlane(p);
  EXPECT_NEAR(q.z(), 0.1f, 1e-6f);
  EXPECT_TRUE(frame.FromPlane(q).isApprox(p, 1e-6f));
  EXPECT_NEAR(frame.u().dot(frame.normal()), 0.f, 1e-6f);
  EXPECT_NEAR(frame.u().cross(frame.v()).dot(frame.normal()), 1.f, 1e-6f);  // right-handed
}

TEST(ConvexHull2D, SquareWithInteriorPoints) {
  std::vector<Eigen::Vector2f> points{{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0.5f, 0.5f}, {0.2f, 0.8f}, {1, 0}};
  const auto hull = ConvexHull2D(points);
  ASSERT_EQ(hull.size(), 4u);
  EXPECT_TRUE(InsideConvexPolygon(hull, Eigen::Vector2f(0.5f, 0.5f)));
  EXPECT_TRUE(InsideConvexPolygon(hull, Eigen::Vector2f(1.f, 0.5f)));  // on the boundary
  EXPECT_FALSE(InsideConvexPolygon(hull, Eigen::Vector2f(1.1f, 0.5f)));
  // Counter-clockwise: positive signed area.
  float area = 0;
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const auto& a = hull[i];
    const auto& b = hull[(i + 1) % hull.size()];
    area += a.x() * b.y() - b.x() * a.y();
  }
  EXPECT_NEAR(area / 2, 1.f, 1e-6f);
}

TEST(MinAreaRectangle, RotatedRectangle) {
  const float angle = 0.5f;
  const Eigen::Vector2f a(std::cos(angle), std::sin(angle)), b(-std::sin(angle), std::cos(angle));
  std::vector<Eigen::Vector2f> corners;
  for (float sa : {-1.f, 1.f}) {
    for (float sb : {-1.f, 1.f}) corners.push_back(Eigen::Vector2f(2, 3) + sa * 0.15f * a + sb * 0.05f * b);
  }
  const auto rect = MinAreaRectangle(ConvexHull2D(corners));
  EXPECT_NEAR(rect.size.x(), 0.3f, 1e-5f);
  EXPECT_NEAR(rect.size.y(), 0.1f, 1e-5f);
  EXPECT_NEAR(std::abs(rect.axis.dot(a)), 1.f, 1e-5f);
  EXPECT_TRUE(rect.center.isApprox(Eigen::Vector2f(2, 3), 1e-5f));
}

// The bisection must agree with testing every edge, boundary included.
TEST(PlaneGeometry, InsideConvexPolygonAgreesWithTheEdgeByEdgeTest) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-1.5f, 1.5f);
  for (int trial = 0; trial < 50; ++trial) {
    std::vector<Eigen::Vector2f> points;
    for (int i = 0; i < 40; ++i) points.emplace_back(u(rng), u(rng));
    const auto hull = ConvexHull2D(points);
    ASSERT_GE(hull.size(), 3u);
    auto reference = [&](const Eigen::Vector2f& p) {
      for (std::size_t i = 0; i < hull.size(); ++i) {
        const auto& a = hull[i];
        const auto& b = hull[(i + 1) % hull.size()];
        if ((a.x() - p.x()) * (b.y() - p.y()) - (a.y() - p.y()) * (b.x() - p.x()) < 0) return false;
      }
      return true;
    };
    for (int k = 0; k < 400; ++k) {
      const Eigen::Vector2f p(u(rng), u(rng));
      ASSERT_EQ(InsideConvexPolygon(hull, p), reference(p)) << p.transpose();
    }
    for (const auto& vertex : hull) EXPECT_TRUE(InsideConvexPolygon(hull, vertex));
    const Eigen::Vector2f mid = (hull[2] + hull[3 % hull.size()]) / 2;
    EXPECT_EQ(InsideConvexPolygon(hull, mid), reference(mid));
  }
}

}  // namespace
}  // namespace percas::annotators
