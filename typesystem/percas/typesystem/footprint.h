#pragma once

#include <Eigen/Core>

#include "percas/types/feature_structure.h"

namespace percas {

enum class FootprintShape { kBox, kRound, kFlat };
PERCAS_ENUM_NAMES(FootprintShape, "box", "round", "flat")

// What the outline of a hypothesis on its support plane looks like (PSORR).
struct Footprint : FeatureStructureOf<Footprint> {
  static constexpr std::string_view kTypeName = "percas.Footprint";
  static constexpr int kTypeVersion = 2;
  static constexpr std::string_view kTypeDoc =
      "2-D primitive of a hypothesis' side surface projected on its support plane: straight "
      "sides (box) or a circle (round); flat when it barely rises above the plane.";

  FootprintShape shape = FootprintShape::kBox;
  float circle_ratio = 0;
  float line_ratio = 0;
  float radius = 0;
  Eigen::Vector3f center = Eigen::Vector3f::Zero();  // circle centre on the plane, sensor frame
  float height = 0;

  void Serialize(FeatureVisitor& v) {
    v("shape", shape, "footprint class");
    v("circle_ratio", circle_ratio, "share of side points within the circle threshold of the best circle");
    v("line_ratio", line_ratio, "share of side points on the two best lines");
    v("radius", radius, "radius of the best circle, metres");
    v("center", center, "centre of the best circle, on the support plane, sensor frame, metres (version 2)");
    v("height", height, "height above the plane, metres");
  }
};

}  // namespace percas
