#include "footprint_fitting.h"
#include "common/plane_geometry.h"
#include "percas/annotator/annotator_spec.h"
#include "percas/plugin.h"
#include "percas/typesystem/plane.h"
#include "common/support_plane.h"

namespace percas::annotators {

class PrimitiveShapeAnnotator final : public Annotator {
 public:
  static void Declare(AnnotatorSpec<PrimitiveShapeAnnotator>& spec) {
    spec.Doc("Footprint of each hypothesis on the support plane: circle against two lines fitted "
             "(RANSAC) to its side surface projected on the plane, flat when it is too low "
             "(percas.Footprint).");
    spec.Reads(View::kCloud).Reads(View::kNormals).Reads(View::kHypotheses).Reads<Plane>().Writes<Footprint>();
    spec.Domain<FootprintShape>("percas.Footprint.shape");
    spec.Options(&PrimitiveShapeAnnotator::options_);
  }

  Status Process(Cas& cas) override {
    const Plane* support = FindSupportPlane(cas);
    if (!support) return Status::Ok();
    const PointCloud& cloud = cas.RequireCloud();
    for (auto& h : cas.hypotheses()) {
      const FootprintFit fit = FitFootprint(cloud, h.indices(), support->coefficients, options_);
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
  FootprintOptions options_;
};

PERCAS_REGISTER_ANNOTATOR(PrimitiveShapeAnnotator, "PrimitiveShapeAnnotator");

}  // namespace percas::annotators
