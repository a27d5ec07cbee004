#include <gtest/gtest.h>

#include "../normal_estimation.h"
#include "percas/testing/annotator_runner.h"
#include "support/test_support.h"

namespace percas::annotators {
namespace {

// A plane tilted 30° about x, 1.5 m ahead: every normal is known.
PointCloud TiltedPlane(int width, int height) {
  PointCloud cloud(width, height);
  const float angle = 0.5235988f;
  const Eigen::Vector3f n(0.f, std::sin(angle), -std::cos(angle));  // towards the camera
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const Eigen::Vector3f ray((u - width / 2.f) / 300.f, (v - height / 2.f) / 300.f, 1.f);
      const float t = -(-1.5f * std::cos(angle)) / n.dot(ray) * -1.f;  // n·p + d = 0, d = 1.5 cos
      cloud.positions()[static_cast<std::size_t>(v) * width + u] = ray * std::abs(t);
    }
  }
  return cloud;
}

double MeanAngleDeg(const PointCloud& cloud, const Eigen::Vector3f& expected) {
  double sum = 0;
  int n = 0;
  for (const auto& normal : cloud.normals()) {
    if (!normal.allFinite()) continue;
    sum += std::acos(std::clamp(static_cast<double>(normal.dot(expected)), -1.0, 1.0));
    ++n;
  }
  return n ? sum / n * 180.0 / 3.14159265358979 : 180.0;
}

TEST(NormalEstimation, OrganizedPlaneNormalsPointToTheSensor) {
  PointCloud cloud = TiltedPlane(80, 60);
  EstimateNormals(cloud, {});
  ASSERT_TRUE(cloud.has_normals());
  const float angle = 0.5235988f;
  EXPECT_LT(MeanAngleDeg(cloud, Eigen::Vector3f(0.f, std::sin(angle), -std::cos(angle))), 1.0);
  std::size_t finite = 0;
  for (const auto& n : cloud.normals()) finite += n.allFinite();
  EXPECT_GT(finite, cloud.size() * 8 / 10);
}

TEST(NormalEstimation, UnorganizedUsesNeighbours) {
  const PointCloud organized = TiltedPlane(40, 30);
  PointCloud cloud(static_cast<int>(organized.size()), 1);
  cloud.positions() = organized.positions();
  cloud.positions()[7] = Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
  EstimateNormals(cloud, {});
  const float angle = 0.5235988f;
  EXPECT_LT(MeanAngleDeg(cloud, Eigen::Vector3f(0.f, std::sin(angle), -std::cos(angle))), 1.0);
  EXPECT_FALSE(cloud.normals()[7].allFinite());
  ASSERT_NE(cloud.FindAttribute("curvature"), nullptr);
  EXPECT_LT((*cloud.FindAttribute("curvature"))[100], 1e-4f);  // a plane is flat
}

TEST(NormalEstimatorAnnotator, WritesNormalsThroughTheHarness) {
  testing::AnnotatorRunner runner("NormalEstimator", "{smoothing_size: 5}");
  Cas cas = test::MakeCas(TiltedPlane(64, 48));
  ASSERT_TRUE(runner.Process(cas).ok());
  EXPECT_TRUE(cas.HasView(View::kNormals));
  EXPECT_EQ(cas.cloud()->FindAttribute("curvature"), nullptr);  // undefined for integral images
}

}  // namespace
}  // namespace percas::annotators
