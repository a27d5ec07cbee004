#include "box_fitting.h"
#include "percas/annotator/annotator_spec.h"
#include "percas/plugin.h"
#include "percas/typesystem/footprint.h"
#include "percas/typesystem/oriented_box.h"
#include "percas/typesystem/plane.h"
#include "common/support_plane.h"

namespace percas::annotators {

class GeometryAnnotator final : public Annotator {
 public:
  static void Declare(AnnotatorSpec<GeometryAnnotator>& spec) {
    spec.Doc("Oriented 3-D bounding box of each hypothesis, one axis along the support plane's "
             "normal and the box extended down to the plane, and its size class by box volume. "
             "Round footprints (percas.Footprint) complete the box to the circle's diameter, since "
             "a partial view shows only half of a cylinder or sphere.");
    spec.Reads(View::kCloud).Reads(View::kHypotheses).Reads<Plane>().ReadsOptional<Footprint>();
    spec.Writes<OrientedBox>().Writes<SizeLabel>();
    spec.Param("complete_round", &GeometryAnnotator::complete_round_,
               "complete the boxes of round footprints to the circle's diameter");
    spec.Attribute<SizeName>("size", "percas.SizeLabel.size", "size class of the bounding box");
    spec.NumericAttribute("volume_l", "percas.SizeLabel.volume_litres", "bounding-box volume, litres");
  }

  Status Process(Cas& cas) override {
    const Annotation* support = FindSupportPlaneAnnotation(cas);
    if (!support) return Status::Ok();  // hypotheses need a plane to stand on
    const auto& plane = static_cast<const Plane&>(*support->value);
    const PointCloud& cloud = cas.RequireCloud();
    for (auto& hypothesis : cas.hypotheses()) {
      BoxFit fit = FitBoxOnPlane(cloud, hypothesis.indices(), plane.coefficients);
      const Footprint* footprint = hypothesis.Find<Footprint>();
      if (complete_round_ && footprint && footprint->shape == FootprintShape::kRound) {
        fit = CompleteRoundFootprint(fit, plane.coefficients, footprint->center, footprint->radius);
      }
      OrientedBox box;
      box.centroid = fit.centroid;
      box.extent = fit.extent;
      box.position = fit.position;
      box.orientation = Eigen::Vector4f(fit.orientation.x(), fit.orientation.y(), fit.orientation.z(),
                                        fit.orientation.w());
      box.supporting_plane = FsRef{support->id};
      cas.Annotate(hypothesis, std::move(box));
      SizeLabel size;
      size.size = SizeOfVolume(fit.volume_litres);
      size.volume_litres = fit.volume_litres;
      cas.Annotate(hypothesis, std::move(size));
    }
    return Status::Ok();
  }

 private:
  bool complete_round_ = true;
};

PERCAS_REGISTER_ANNOTATOR(GeometryAnnotator, "GeometryAnnotator");

}  // namespace percas::annotators
