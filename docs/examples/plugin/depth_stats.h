#pragma once

// The plugin's own type, in a header so that tests and executives read it
// typed: cas.Select<depth_statistics::DepthStats>().
#include <percas/types/feature_structure.h>

namespace depth_statistics {

// Declared once: its features are what the JSON output, the memory and
// `percas describe --types` see.
struct DepthStats : percas::FeatureStructureOf<DepthStats> {
  static constexpr std::string_view kTypeName = "example.DepthStats";
  static constexpr int kTypeVersion = 1;
  static constexpr std::string_view kTypeDoc = "Depth range of the measured points.";
  double min_depth = 0, median_depth = 0, max_depth = 0;
  void Serialize(percas::FeatureVisitor& v) {
    v("min_depth", min_depth, "metres");
    v("median_depth", median_depth, "metres");
    v("max_depth", max_depth, "metres");
  }
};

}  // namespace depth_statistics
