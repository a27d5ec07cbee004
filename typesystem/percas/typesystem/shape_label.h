#pragma once

#include "percas/types/feature_structure.h"

namespace percas {

enum class ShapeName { kBox, kCylinder, kSphere, kFlat, kOther };
PERCAS_ENUM_NAMES(ShapeName, "box", "cylinder", "sphere", "flat", "other")

struct ShapeLabel : FeatureStructureOf<ShapeLabel> {
  static constexpr std::string_view kTypeName = "percas.ShapeLabel";
  static constexpr int kTypeVersion = 1;
  static constexpr std::string_view kTypeDoc =
      "Primitive shape of a hypothesis; the annotation's confidence says how sure.";

  ShapeName shape = ShapeName::kOther;

  void Serialize(FeatureVisitor& v) { v("shape", shape, "primitive shape class"); }
};

}  // namespace percas
