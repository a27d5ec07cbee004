#pragma once

#include <cstdint>

#include "percas/types/feature_structure.h"

namespace percas::annotators {

// Registered by the plugin, not by libpercas: plugins own their types.
struct PointCount : FeatureStructureOf<PointCount> {
  static constexpr std::string_view kTypeName = "example.PointCount";
  static constexpr int kTypeVersion = 1;
  static constexpr std::string_view kTypeDoc = "How many points of a frame hold a measurement.";

  std::int64_t total = 0;
  std::int64_t finite = 0;
  std::int64_t in_range = 0;
  double valid_fraction = 0;

  void Serialize(FeatureVisitor& v) {
    v("total", total, "points in the cloud");
    v("finite", finite, "points with finite coordinates");
    v("in_range", in_range, "finite points between min_depth and max_depth");
    v("valid_fraction", valid_fraction, "in_range / total");
  }
};

}  // namespace percas::annotators
