#include "percas/annotator/annotator_spec.h"
#include "percas/plugin.h"
#include "percas/typesystem/footprint.h"
#include "percas/typesystem/plane.h"
#include "common/support_plane.h"
#include "primitive_fitting.h"

namespace percas::annotators {

class SacModelAnnotator final : public Annotator {
 public:
  static void Declare(AnnotatorSpec<SacModelAnnotator>& spec) {
    spec.Doc("3-D sphere and upright-cylinder fits (PCL RANSAC with normals) on the hypotheses "
             "whose footprint is round; each fit is a percas.PrimitiveFit with its inlier ratio.");
    spec.Reads(View::kCloud).Reads(View::kNormals).Reads(View::kHypotheses).Reads<Plane>().Reads<Footprint>();
    spec.Writes<PrimitiveFit>();
    spec.Options(&SacModelAnnotator::options_);
    spec.Param("only_round", &SacModelAnnotator::only_round_,
               "fit only hypotheses whose footprint is round (boxes cannot be spheres or cylinders)");
  }

  Status Process(Cas& cas) override {
    const Plane* support = FindSupportPlane(cas);
    if (!support) return Status::Ok();
    const PointCloud& cloud = cas.RequireCloud();
    const Eigen::Vector3f up = support->coefficients.head<3>().normalized();
    for (auto& h : cas.hypotheses()) {
      const Footprint* footprint = h.Find<Footprint>();
      if (only_round_ && !(footprint && footprint->shape == FootprintShape::kRound)) continue;
      for (const auto& fit : {FitSphere(cloud, h.indices(), options_), FitCylinder(cloud, h.indices(), up, options_)}) {
        if (!fit) continue;
        PrimitiveFit out;
        out.model = fit->model;
        out.inlier_ratio = fit->inlier_ratio;
        out.radius = fit->radius;
        out.center = fit->center;
        out.axis = fit->axis;
        cas.Annotate(h, out, fit->inlier_ratio);
      }
    }
    return Status::Ok();
  }

 private:
  PrimitiveFitOptions options_;
  bool only_round_ = true;
};

PERCAS_REGISTER_ANNOTATOR(SacModelAnnotator, "SacModelAnnotator");

}  // namespace percas::annotators
