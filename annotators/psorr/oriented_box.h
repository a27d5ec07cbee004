#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

namespace percas::annotators::psorr {

// A box with its own axes: centre, unit axes as the columns of `axes`, and
// half the side lengths along them.
struct OrientedBox3 {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
  Eigen::Vector3d half_extent = Eigen::Vector3d::Zero();

  double Volume() const { return 8 * half_extent.prod(); }
  std::array<Eigen::Vector3d, 8> Corners() const;
};

// Volume of the intersection of two boxes: box `a` clipped by the six
// half-spaces of `b` (exact up to rounding; 0 when they are disjoint).
double IntersectionVolume(const OrientedBox3& a, const OrientedBox3& b);

// The smallest box with one axis along `normal` around points of a plane:
// the minimum-area rectangle of their projected convex hull (rotating
// calipers), as thick as the points are.
OrientedBox3 PlaneBox(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& normal);

// The box of a cylinder: along the axis from the lowest to the highest
// point, 2r × 2r across it.
OrientedBox3 CylinderBox(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& axis_point,
                         const Eigen::Vector3d& axis, double radius);

}  // namespace percas::annotators::psorr
