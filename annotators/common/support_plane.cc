#include "support_plane.h"

namespace percas::annotators {

const Annotation* FindSupportPlaneAnnotation(const Cas& cas) {
  const Annotation* support = nullptr;
  for (const auto& a : cas.scene_annotations()) {
    if (a.value->type_name() == Plane::kTypeName && static_cast<const Plane&>(*a.value).role == PlaneRole::kSupport) {
      support = &a;
    }
  }
  return support;
}

const Plane* FindSupportPlane(const Cas& cas) {
  const Annotation* a = FindSupportPlaneAnnotation(cas);
  return a ? static_cast<const Plane*>(a->value.get()) : nullptr;
}

}  // namespace percas::annotators
