#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "percas/cas/point_cloud.h"
#include "percas/typesystem/size_label.h"

namespace percas::annotators {

struct BoxFit {
  Eigen::Vector3f centroid = Eigen::Vector3f::Zero();  // mean of the points
  Eigen::Vector3f extent = Eigen::Vector3f::Zero();    // sides along x, y (on the plane), z (normal)
  Eigen::Vector3f position = Eigen::Vector3f::Zero();  // box centre
  Eigen::Quaternionf orientation = Eigen::Quaternionf::Identity();  // columns x, y, plane normal
  double volume_litres = 0;
};

// The oriented box of points standing on a plane: its footprint is the
// minimum-area rectangle of the points projected on the plane, its height
// runs from the plane (partial views see no bottom) to the 99th percentile
// of the points' heights, so single outliers do not stretch it.
BoxFit FitBoxOnPlane(const PointCloud& cloud, const std::vector<int>& indices, const Eigen::Vector4f& plane);

// A partial view of a cylinder or sphere shows about half its footprint, so
// the box of its points is too thin along the view. Given the footprint
// circle (centre on the plane, radius), the box is centred on the circle
// and both sides on the plane become at least its diameter. A circle wider
// than 1.3 × the box's longer side (+1 cm) is a bad fit and is ignored.
BoxFit CompleteRoundFootprint(const BoxFit& fit, const Eigen::Vector4f& plane, const Eigen::Vector3f& center,
                              float radius);


}  // namespace percas::annotators
