#pragma once

#include <vector>

#include "percas/cas/point_cloud.h"
#include "percas/typesystem/color_labels.h"

namespace percas::annotators {

struct Hsv {
  float h;  // degrees [0, 360)
  float s;  // [0, 1]
  float v;  // [0, 1]
};
Hsv ToHsv(const Rgb& rgb);

// The vocabulary colour of one pixel (thresholds in docs/annotators.md):
// dark is black; unsaturated is white or grey by brightness; otherwise the
// hue sector names it.
ColorName NameOf(const Rgb& rgb);

struct ColorSummary {
  std::vector<ColorName> colors;  // most frequent first, each with ratio >= min_ratio
  std::vector<float> ratios;
  std::vector<float> histogram;   // hue_bins × sat_bins × val_bins, sums to 1
};

inline constexpr int kHueBins = 12;
inline constexpr int kSatBins = 4;
inline constexpr int kValBins = 4;

// Colours of the given points. The most frequent colour is always named;
// others only when they cover at least min_ratio of the points.
ColorSummary SummarizeColors(const std::vector<Rgb>& colors, const std::vector<int>& indices, float min_ratio);

}  // namespace percas::annotators
