#pragma once

#include "percas/types/feature_structure.h"

namespace percas {

enum class SizeName { kSmall, kMedium, kBig };
PERCAS_ENUM_NAMES(SizeName, "small", "medium", "big")

struct SizeLabel : FeatureStructureOf<SizeLabel> {
  static constexpr std::string_view kTypeName = "percas.SizeLabel";
  static constexpr int kTypeVersion = 1;
  static constexpr std::string_view kTypeDoc =
      "Size class by bounding-box volume: small < 0.5 L, medium 0.5-3 L, big > 3 L.";

  SizeName size = SizeName::kSmall;
  double volume_litres = 0;

  void Serialize(FeatureVisitor& v) {
    v("size", size, "size class");
    v("volume_litres", volume_litres, "bounding-box volume the class was chosen by, litres");
  }
};

// The one definition of the size classes, by bounding-box volume (what
// GeometryAnnotator writes and the scene generator's truth says).
inline constexpr double kSmallBelowLitres = 0.5;
inline constexpr double kBigAboveLitres = 3.0;
constexpr SizeName SizeOfVolume(double litres) noexcept {
  if (litres < kSmallBelowLitres) return SizeName::kSmall;
  if (litres <= kBigAboveLitres) return SizeName::kMedium;
  return SizeName::kBig;
}

}  // namespace percas
