#pragma once

#include <vector>

#include "percas/types/feature_structure.h"

namespace percas {

// The colour vocabulary, in hue order then achromatic (docs/type-system.md).
enum class ColorName { kRed, kOrange, kYellow, kGreen, kCyan, kBlue, kPurple, kPink, kWhite, kGrey, kBlack };
PERCAS_ENUM_NAMES(ColorName, "red", "orange", "yellow", "green", "cyan", "blue", "purple", "pink",
                  "white", "grey", "black")

struct ColorLabels : FeatureStructureOf<ColorLabels> {
  static constexpr std::string_view kTypeName = "percas.ColorLabels";
  static constexpr int kTypeVersion = 1;
  static constexpr std::string_view kTypeDoc =
      "Symbolic colours of a hypothesis with the fraction of its points each covers, most "
      "frequent first, and the HSV histogram they were read from.";

  std::vector<ColorName> colors;
  std::vector<float> ratios;
  NumericArray hsv_histogram;

  void Serialize(FeatureVisitor& v) {
    v("colors", colors, "colours covering a significant fraction of the points");
    v("ratios", ratios, "fraction of points of each colour, same order as colors");
    v("hsv_histogram", hsv_histogram, "normalised hue × saturation × value histogram");
  }
};

}  // namespace percas
