#pragma once

#include "percas/types/feature_structure.h"

namespace percas {

enum class GlobalDescriptorMethod { kVfh, kEsf };
PERCAS_ENUM_NAMES(GlobalDescriptorMethod, "vfh", "esf")

// One whole-object shape descriptor per hypothesis (PCL), compared by
// histogram distance for recognition and identity.
struct GlobalDescriptor : FeatureStructureOf<GlobalDescriptor> {
  static constexpr std::string_view kTypeName = "percas.GlobalDescriptor";
  static constexpr int kTypeVersion = 1;
  static constexpr std::string_view kTypeDoc =
      "A PCL global shape descriptor of a hypothesis' points: VFH (308 bins, needs normals) or "
      "ESF (640 bins), each normalised to sum 1.";

  GlobalDescriptorMethod method = GlobalDescriptorMethod::kVfh;
  NumericArray histogram;  // float32 [bins]

  void Serialize(FeatureVisitor& v) {
    v("method", method, "which descriptor");
    v("histogram", histogram, "float32 [bins], normalised to sum 1");
  }
};

}  // namespace percas
