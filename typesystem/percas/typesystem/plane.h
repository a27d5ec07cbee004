#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "percas/types/feature_structure.h"

namespace percas {

// A supporting surface found in the scene (scene-level annotation).
struct Plane : FeatureStructureOf<Plane> {
  static constexpr std::string_view kTypeName = "percas.Plane";
  static constexpr int kTypeVersion = 1;
  static constexpr std::string_view kTypeDoc =
      "A planar supporting surface in the sensor frame: ax + by + cz + d = 0 with a unit normal "
      "pointing towards the camera.";

  Eigen::Vector4f coefficients = Eigen::Vector4f::Zero();
  std::int64_t inlier_count = 0;
  std::vector<Eigen::Vector3f> hull;

  void Serialize(FeatureVisitor& v) {
    v("coefficients", coefficients, "a, b, c, d; (a, b, c) is the unit normal towards the camera");
    v("inlier_count", inlier_count, "cloud points within the plane's distance threshold");
    v("hull", hull, "convex hull of the inliers projected on the plane, metres, counter-clockwise");
  }
};

}  // namespace percas
