#pragma once

#include <Eigen/Core>

#include "percas/types/feature_structure.h"

namespace percas {

enum class PrimitiveModel { kCylinder, kSphere };
PERCAS_ENUM_NAMES(PrimitiveModel, "cylinder", "sphere")

// A 3-D sample-consensus model fitted to a hypothesis' points.
struct PrimitiveFit : FeatureStructureOf<PrimitiveFit> {
  static constexpr std::string_view kTypeName = "percas.PrimitiveFit";
  static constexpr int kTypeVersion = 1;
  static constexpr std::string_view kTypeDoc =
      "A cylinder or sphere fitted by RANSAC to a hypothesis' points, with its inlier ratio.";

  PrimitiveModel model = PrimitiveModel::kCylinder;
  float inlier_ratio = 0;
  float radius = 0;
  Eigen::Vector3f center = Eigen::Vector3f::Zero();  // sphere centre, or a point on the cylinder axis
  Eigen::Vector3f axis = Eigen::Vector3f::Zero();    // cylinder axis (unit); zero for spheres

  void Serialize(FeatureVisitor& v) {
    v("model", model, "which model");
    v("inlier_ratio", inlier_ratio, "share of the sampled points within the distance threshold");
    v("radius", radius, "metres");
    v("center", center, "sphere centre, or a point on the cylinder axis, metres");
    v("axis", axis, "cylinder axis direction (unit); zero for a sphere");
  }
};

}  // namespace percas
