#include "support_plane.h"

namespace percas::annotators {

const Annotation* FindSupportPlaneAnnotation(const Cas& cas) {
  const Annotation* support = nullptr;
  for (const auto& a : cas.scene_annotations()) {
    const Plane* plane = FeatureAs<Plane>(*a.value);
    if (plane && plane->role == PlaneRole::kSupport) {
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
