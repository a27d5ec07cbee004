#pragma once

#include <vector>

#include "percas/typesystem/footprint.h"
#include "percas/typesystem/primitive_fit.h"
#include "percas/typesystem/shape_label.h"

namespace percas::annotators {

struct ShapeDecision {
  ShapeName shape = ShapeName::kOther;
  float confidence = 0;
};

// One shape from the evidence, in this order: a flat footprint is flat; a
// 3-D fit with inlier ratio >= min_ratio names sphere or cylinder (the
// better one); a round footprint without such a fit is a cylinder with its
// circle ratio as confidence; a box footprint is a box; otherwise other.
ShapeDecision DecideShape(const Footprint* footprint, const std::vector<const PrimitiveFit*>& fits, float min_ratio);

}  // namespace percas::annotators
