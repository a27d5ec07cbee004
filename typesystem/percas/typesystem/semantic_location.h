#pragma once

#include <Eigen/Core>
#include <string>

#include "percas/types/feature_structure.h"

namespace percas {

// Where a hypothesis is in the robot's semantic map: the named region
// ("table", "counter", "shelf") that contains its centroid in the world frame.
struct SemanticLocation : FeatureStructureOf<SemanticLocation> {
  static constexpr std::string_view kTypeName = "percas.SemanticLocation";
  static constexpr int kTypeVersion = 1;
  static constexpr std::string_view kTypeDoc =
      "The semantic-map region containing a hypothesis' centroid (world frame), as used by "
      "queries such as (location table).";

  std::string location;  // region name
  Eigen::Vector3d position_world = Eigen::Vector3d::Zero();

  void Serialize(FeatureVisitor& v) {
    v("location", location, "name of the semantic-map region that contains the centroid");
    v("position_world", position_world, "centroid of the hypothesis' points in the world frame, metres");
  }
};

}  // namespace percas
