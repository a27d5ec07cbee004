#include "percas/annotator/annotator_spec.h"
#include "percas/plugin.h"
#include "shape_decision.h"

namespace percas::annotators {

class ShapeAnnotator final : public Annotator {
 public:
  static void Declare(AnnotatorSpec<ShapeAnnotator>& spec) {
    spec.Doc("One final shape per hypothesis (box, cylinder, sphere, flat or other) from its "
             "footprint and 3-D primitive fits, with a confidence (percas.ShapeLabel).");
    spec.Reads(View::kHypotheses).Reads<Footprint>().ReadsOptional<PrimitiveFit>().Writes<ShapeLabel>();
    spec.Attribute<ShapeName>("shape", "percas.ShapeLabel.shape", "primitive shape class");
    spec.Param("min_ratio", &ShapeAnnotator::min_ratio_,
               "a 3-D fit names the shape when at least this share of the points are its inliers "
               "(the RoboSherlock paper used 0.6)")
        .Range(0.0, 1.0);
  }

  Status Process(Cas& cas) override {
    for (auto& h : cas.hypotheses()) {
      const ShapeDecision decision =
          DecideShape(h.Find<Footprint>(), h.Select<PrimitiveFit>(), static_cast<float>(min_ratio_));
      ShapeLabel label;
      label.shape = decision.shape;
      cas.Annotate(h, label, decision.confidence);
    }
    return Status::Ok();
  }

 private:
  double min_ratio_ = 0.6;
};

PERCAS_REGISTER_ANNOTATOR(ShapeAnnotator, "ShapeAnnotator");

}  // namespace percas::annotators
