#pragma once

#include <string>

#include "percas/types/feature_structure.h"

namespace percas {

struct ObjectIdentity : FeatureStructureOf<ObjectIdentity> {
  static constexpr std::string_view kTypeName = "percas.ObjectIdentity";
  static constexpr int kTypeVersion = 1;
  static constexpr std::string_view kTypeDoc =
      "The long-lived object a hypothesis was resolved to by the perceptual memory.";

  std::string object_id;

  void Serialize(FeatureVisitor& v) { v("object_id", object_id, "id of the object in memory"); }
};

}  // namespace percas
