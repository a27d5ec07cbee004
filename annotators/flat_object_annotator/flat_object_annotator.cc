#include "common/cluster_roi.h"
#include "flat_detection.h"
#include "percas/annotator/annotator_spec.h"
#include "percas/plugin.h"
#include "percas/typesystem/plane.h"
#include "common/support_plane.h"

namespace percas::annotators {

class FlatObjectAnnotator final : public Annotator {
 public:
  static void Declare(AnnotatorSpec<FlatObjectAnnotator>& spec) {
    spec.Doc("Extra hypotheses for objects too flat for 3-D clustering (cutlery, paper): points on "
             "the support plane whose colour differs from the plane's own colour distribution.");
    spec.Reads(View::kCloud).Reads<Plane>().Writes(View::kHypotheses);
    spec.Options(&FlatObjectAnnotator::options_);
  }

  Status Process(Cas& cas) override {
    const Plane* support = FindSupportPlane(cas);
    if (!support) return Status::Ok();
    const PointCloud& cloud = cas.RequireCloud();
    std::vector<char> taken(cloud.size(), 0);
    for (const auto& h : cas.hypotheses()) {
      for (int i : h.indices()) taken[static_cast<std::size_t>(i)] = 1;
    }
    for (auto& indices : DetectFlatObjects(cloud, support->coefficients, support->hull, taken, options_)) {
      const Roi roi = RoiOf(indices, cloud.width());
      cas.AddHypothesis(std::move(indices), roi);
    }
    return Status::Ok();
  }

 private:
  FlatObjectOptions options_;
};

PERCAS_REGISTER_ANNOTATOR(FlatObjectAnnotator, "FlatObjectAnnotator");

}  // namespace percas::annotators
