#pragma once

#include <Eigen/Core>
#include <vector>

namespace percas::annotators {

// An orthonormal frame on a plane n·p + d = 0: origin on the plane, u and v
// spanning it, n its unit normal. Maps points to (u, v, height above plane).
class PlaneFrame {
 public:
  explicit PlaneFrame(const Eigen::Vector4f& coefficients);
  Eigen::Vector3f ToPlane(const Eigen::Vector3f& p) const;    // (u, v, height)
  Eigen::Vector3f FromPlane(const Eigen::Vector3f& q) const;  // inverse of ToPlane
  const Eigen::Vector3f& normal() const noexcept { return n_; }
  const Eigen::Vector3f& u() const noexcept { return u_; }
  const Eigen::Vector3f& v() const noexcept { return v_; }

 private:
  Eigen::Vector3f n_, u_, v_, origin_;
};

// The height an object reaches above its plane: the 99th percentile of its
// points' heights, so that single outliers do not stretch it. Reorders
// `heights`; 0 when empty.
float TopHeight(std::vector<float>& heights);

// A plane's 3-D hull as the convex polygon of its (u, v) coordinates.
std::vector<Eigen::Vector2f> HullInPlane(const PlaneFrame& frame, const std::vector<Eigen::Vector3f>& hull);

// Convex hull (Andrew's monotone chain), counter-clockwise, no repeated
// first point. Fewer than 3 distinct points come back as they are.
std::vector<Eigen::Vector2f> ConvexHull2D(std::vector<Eigen::Vector2f> points);

// True when p lies inside or on the convex, counter-clockwise polygon.
bool InsideConvexPolygon(const std::vector<Eigen::Vector2f>& polygon, const Eigen::Vector2f& p);

// The minimum-area rectangle around a convex polygon (rotating calipers):
// centre, unit axis of the first side, and the two side lengths (first ≥ second).
struct Rectangle2D {
  Eigen::Vector2f center = Eigen::Vector2f::Zero();
  Eigen::Vector2f axis = Eigen::Vector2f::UnitX();
  Eigen::Vector2f size = Eigen::Vector2f::Zero();
};
Rectangle2D MinAreaRectangle(const std::vector<Eigen::Vector2f>& hull);

}  // namespace percas::annotators
