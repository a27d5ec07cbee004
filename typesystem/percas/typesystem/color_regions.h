#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "percas/types/feature_structure.h"

namespace percas {

// What the colour segmentation found on one hypothesis: one entry per colour
// label its points were given, largest first. Label names are strings, not
// the ColorName enum, because a colour model file may define its own labels.
struct ColorRegions : FeatureStructureOf<ColorRegions> {
  static constexpr std::string_view kTypeName = "percas.ColorRegions";
  static constexpr int kTypeVersion = 1;
  static constexpr std::string_view kTypeDoc =
      "Colour regions of a hypothesis from the graph-cut colour segmentation: per label its points, "
      "their share and mean HSV, largest first.";

  std::vector<std::string> labels;
  std::vector<std::int64_t> point_counts;
  std::vector<float> ratios;
  std::vector<Eigen::Vector3f> mean_hsv;

  void Serialize(FeatureVisitor& v) {
    v("labels", labels, "colour label names (of the colour model), largest region first");
    v("point_counts", point_counts, "points given each label");
    v("ratios", ratios, "share of the hypothesis' labelled points given each label");
    v("mean_hsv", mean_hsv, "mean hue (degrees, circular), saturation and value [0, 1] of each label's points");
  }
};

}  // namespace percas
