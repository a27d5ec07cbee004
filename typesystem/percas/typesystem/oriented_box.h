#pragma once

#include <Eigen/Core>

#include "percas/types/feature_structure.h"

namespace percas {

// Where an object hypothesis is and how large it is.
struct OrientedBox : FeatureStructureOf<OrientedBox> {
  static constexpr std::string_view kTypeName = "percas.OrientedBox";
  static constexpr int kTypeVersion = 1;
  static constexpr std::string_view kTypeDoc =
      "Oriented 3-D bounding box of a hypothesis in the sensor frame, one axis along its "
      "supporting plane's normal.";

  Eigen::Vector3f centroid = Eigen::Vector3f::Zero();
  Eigen::Vector3f extent = Eigen::Vector3f::Zero();
  Eigen::Vector3f position = Eigen::Vector3f::Zero();
  Eigen::Vector4f orientation{0.f, 0.f, 0.f, 1.f};
  FsRef supporting_plane;

  void Serialize(FeatureVisitor& v) {
    v("centroid", centroid, "mean of the hypothesis' points, metres");
    v("extent", extent, "box side lengths along its axes x, y, z, metres");
    v("position", position, "box centre, metres");
    v("orientation", orientation, "box axes as a unit quaternion qx, qy, qz, qw");
    v("supporting_plane", supporting_plane, "the percas.Plane the box stands on, if any");
  }
};

}  // namespace percas
