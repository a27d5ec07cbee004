#include "shape_decision.h"

namespace percas::annotators {

ShapeDecision DecideShape(const Footprint* footprint, const std::vector<const PrimitiveFit*>& fits, float min_ratio) {
  if (footprint && footprint->shape == FootprintShape::kFlat) return {ShapeName::kFlat, 1.f};
  const PrimitiveFit* best = nullptr;
  for (const auto* fit : fits) {
    if (fit->inlier_ratio >= min_ratio && (!best || fit->inlier_ratio > best->inlier_ratio)) best = fit;
  }
  if (best) {
    return {best->model == PrimitiveModel::kSphere ? ShapeName::kSphere : ShapeName::kCylinder, best->inlier_ratio};
  }
  if (footprint && footprint->shape == FootprintShape::kRound) return {ShapeName::kCylinder, footprint->circle_ratio};
  if (footprint && footprint->shape == FootprintShape::kBox) return {ShapeName::kBox, footprint->line_ratio};
  return {ShapeName::kOther, 0.f};
}

}  // namespace percas::annotators
