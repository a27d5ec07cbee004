#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "percas/types/feature_structure.h"

namespace percas {

// What a plane is in the scene: the surface objects stand on (table,
// counter, shelf board), the floor, a wall, or something else.
enum class PlaneRole { kSupport, kFloor, kWall, kOther };
PERCAS_ENUM_NAMES(PlaneRole, "support", "floor", "wall", "other")

// A supporting surface found in the scene (scene-level annotation).
struct Plane : FeatureStructureOf<Plane> {
  static constexpr std::string_view kTypeName = "percas.Plane";
  static constexpr int kTypeVersion = 1;
  static constexpr std::string_view kTypeDoc =
      "A plane found in the scene, in the sensor frame: ax + by + cz + d = 0 with a unit normal "
      "pointing towards the camera.";

  Eigen::Vector4f coefficients = Eigen::Vector4f::Zero();
  std::int64_t inlier_count = 0;
  std::vector<Eigen::Vector3f> hull;
  PlaneRole role = PlaneRole::kOther;

  void Serialize(FeatureVisitor& v) {
    v("coefficients", coefficients, "a, b, c, d; (a, b, c) is the unit normal towards the camera");
    v("inlier_count", inlier_count, "cloud points within the plane's distance threshold");
    v("hull", hull, "convex hull of the inliers projected on the plane, metres, counter-clockwise");
    v("role", role, "support: objects stand on it (the chosen table); floor; wall; other");
  }
};

}  // namespace percas
