#include "footprint_fitting.h"
#include "plane_geometry.h"
#include "percas/annotator/annotator_spec.h"
#include "percas/plugin.h"
#include "percas/typesystem/plane.h"
#include "support_plane.h"

namespace percas::annotators {

class PrimitiveShapeAnnotator final : public Annotator {
 public:
  static void Declare(AnnotatorSpec<PrimitiveShapeAnnotator>& spec) {
    spec.Doc("Footprint of each hypothesis on the support plane: circle against two lines fitted "
             "(RANSAC) to its side surface projected on the plane, flat when it is too low "
             "(percas.Footprint).");
    spec.Reads(View::kCloud).Reads(View::kNormals).Reads(View::kHypotheses).Reads<Plane>().Writes<Footprint>();
    spec.Domain("percas.Footprint.shape", {"box", "round", "flat"});
    spec.Param("flat_height", &PrimitiveShapeAnnotator::flat_height_, "lower hypotheses are flat, metres")
        .Range(0.0, 0.2);
    spec.Param("distance", &PrimitiveShapeAnnotator::distance_, "RANSAC inlier distance, metres").Range(0.0005, 0.05);
    spec.Param("round_ratio", &PrimitiveShapeAnnotator::round_ratio_,
               "round when the circle explains this share of what two lines explain")
        .Range(0.0, 2.0);
    spec.Param("max_points", &PrimitiveShapeAnnotator::max_points_, "side points sampled per hypothesis")
        .Range(20, 100000);
  }

  Status Process(Cas& cas) override {
    const Plane* support = FindSupportPlane(cas);
    if (!support) return Status::Ok();
    FootprintOptions options;
    options.flat_height = static_cast<float>(flat_height_);
    options.distance = static_cast<float>(distance_);
    options.round_ratio = static_cast<float>(round_ratio_);
    options.max_points = static_cast<int>(max_points_);
    const PointCloud& cloud = cas.RequireCloud();
    for (auto& h : cas.hypotheses()) {
      const FootprintFit fit = FitFootprint(cloud, h.indices(), support->coefficients, options);
      Footprint footprint;
      footprint.shape = fit.shape;
      footprint.circle_ratio = fit.circle_ratio;
      footprint.line_ratio = fit.line_ratio;
      footprint.radius = fit.radius;
      footprint.center = PlaneFrame(support->coefficients).FromPlane({fit.center.x(), fit.center.y(), 0.f});
      footprint.height = fit.height;
      const float confidence = fit.shape == FootprintShape::kFlat ? 1.f : std::max(fit.circle_ratio, fit.line_ratio);
      cas.Annotate(h, footprint, confidence);
    }
    return Status::Ok();
  }

 private:
  double flat_height_ = 0.015;
  double distance_ = 0.003;
  double round_ratio_ = 0.78;
  std::int64_t max_points_ = 600;
};

PERCAS_REGISTER_ANNOTATOR(PrimitiveShapeAnnotator, "PrimitiveShapeAnnotator");

}  // namespace percas::annotators
