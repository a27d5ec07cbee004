#include "color_naming.h"

#include <algorithm>
#include <array>

namespace percas::annotators {

Hsv ToHsv(const Rgb& rgb) {
  const float r = rgb[0] / 255.f, g = rgb[1] / 255.f, b = rgb[2] / 255.f;
  const float max = std::max({r, g, b}), min = std::min({r, g, b});
  const float delta = max - min;
  Hsv out{0.f, max > 0 ? delta / max : 0.f, max};
  if (delta > 0) {
    if (max == r) {
      out.h = 60.f * ((g - b) / delta);
    } else if (max == g) {
      out.h = 60.f * ((b - r) / delta + 2.f);
    } else {
      out.h = 60.f * ((r - g) / delta + 4.f);
    }
    if (out.h < 0) out.h += 360.f;
  }
  return out;
}

ColorName NameOf(const Rgb& rgb) {
  const Hsv c = ToHsv(rgb);
  if (c.v < 0.22f) return ColorName::kBlack;
  if (c.s < 0.18f) return c.v > 0.58f ? ColorName::kWhite : ColorName::kGrey;
  if (c.h < 15.f || c.h >= 345.f) return ColorName::kRed;
  if (c.h < 40.f) return ColorName::kOrange;
  if (c.h < 70.f) return ColorName::kYellow;
  if (c.h < 165.f) return ColorName::kGreen;
  if (c.h < 195.f) return ColorName::kCyan;
  if (c.h < 255.f) return ColorName::kBlue;
  if (c.h < 290.f) return ColorName::kPurple;
  return ColorName::kPink;
}

ColorSummary SummarizeColors(const std::vector<Rgb>& colors, const std::vector<int>& indices, float min_ratio) {
  ColorSummary summary;
  summary.histogram.assign(kHueBins * kSatBins * kValBins, 0.f);
  constexpr std::size_t kNames = 11;
  std::array<std::size_t, kNames> counts{};
  for (int i : indices) {
    const Rgb& rgb = colors[static_cast<std::size_t>(i)];
    ++counts[static_cast<std::size_t>(NameOf(rgb))];
    const Hsv c = ToHsv(rgb);
    const int hb = std::min(kHueBins - 1, static_cast<int>(c.h / 360.f * kHueBins));
    const int sb = std::min(kSatBins - 1, static_cast<int>(c.s * kSatBins));
    const int vb = std::min(kValBins - 1, static_cast<int>(c.v * kValBins));
    summary.histogram[static_cast<std::size_t>((hb * kSatBins + sb) * kValBins + vb)] += 1.f;
  }
  if (indices.empty()) return summary;
  const float total = static_cast<float>(indices.size());
  for (auto& bin : summary.histogram) bin /= total;
  std::array<std::size_t, kNames> order{};
  for (std::size_t k = 0; k < kNames; ++k) order[k] = k;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return counts[a] > counts[b]; });
  for (std::size_t rank = 0; rank < kNames; ++rank) {
    const float ratio = static_cast<float>(counts[order[rank]]) / total;
    if (ratio <= 0 || (rank > 0 && ratio < min_ratio)) break;
    summary.colors.push_back(static_cast<ColorName>(order[rank]));
    summary.ratios.push_back(ratio);
  }
  return summary;
}

}  // namespace percas::annotators
