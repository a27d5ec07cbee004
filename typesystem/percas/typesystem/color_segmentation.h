#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "percas/types/feature_structure.h"

namespace percas {

// The frame-level record of one graph-cut colour segmentation: the legend of
// the per-point colour-label view (View::kColorLabels) and how the energy
// minimisation went, so a result can be checked and reproduced.
struct ColorSegmentation : FeatureStructureOf<ColorSegmentation> {
  static constexpr std::string_view kTypeName = "percas.ColorSegmentation";
  static constexpr int kTypeVersion = 1;
  static constexpr std::string_view kTypeDoc =
      "Legend and energy of the graph-cut colour segmentation of a frame: the per-point view "
      "color_labels holds indices into labels.";

  std::vector<std::string> labels;
  std::string model;
  std::string method;
  double energy = 0;
  double initial_energy = 0;
  std::int64_t cycles = 0;
  std::int64_t labelled_points = 0;

  void Serialize(FeatureVisitor& v) {
    v("labels", labels, "colour label names; the per-point view holds indices into this list");
    v("model", model, "the colour model file, or 'default' for the built-in vocabulary");
    v("method", method, "expansion (alpha-expansion) or swap (alpha-beta swap)");
    v("energy", energy, "data + smoothness energy of the final labelling, summed over all regions");
    v("initial_energy", initial_energy, "energy of the per-point best-fit labelling the moves started from");
    v("cycles", cycles, "largest number of move cycles any region needed");
    v("labelled_points", labelled_points, "points given a label");
  }
};

}  // namespace percas
