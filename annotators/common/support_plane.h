#pragma once

#include "percas/cas/cas.h"
#include "percas/typesystem/plane.h"

namespace percas::annotators {

// The scene's percas.Plane annotation with role support (the last one when
// several steps added one), or nullptr: what objects stand on.
const Annotation* FindSupportPlaneAnnotation(const Cas& cas);
const Plane* FindSupportPlane(const Cas& cas);

}  // namespace percas::annotators
