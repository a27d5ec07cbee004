#include "cluster_extraction.h"
#include "percas/annotator/annotator_spec.h"
#include "percas/plugin.h"
#include "percas/typesystem/plane.h"
#include "common/support_plane.h"

namespace percas::annotators {

class ClusterExtractor final : public Annotator {
 public:
  static void Declare(AnnotatorSpec<ClusterExtractor>& spec) {
    spec.Doc("Object hypotheses: connected clusters of the points above the support plane that "
             "stand on it (mostly over its hull, or touching it near the hull), split at concave "
             "boundaries (touching and stacked objects), without walls that bound the support, with the "
             "floors inside open containers. Frames "
             "without a support plane get none.");
    spec.Reads(View::kCloud).Reads<Plane>().Writes(View::kHypotheses);
    spec.Options(&ClusterExtractor::options_);
  }

  Status Process(Cas& cas) override {
    const Plane* support = FindSupportPlane(cas);
    if (!support) return Status::Ok();  // nothing to stand on: no hypotheses, not an error
    const PointCloud& cloud = cas.RequireCloud();
    for (auto& indices : ExtractClusters(cloud, support->coefficients, support->hull, options_)) {
      const Roi roi = cloud.organized() ? RoiOf(indices, cloud.width()) : Roi{};
      cas.AddHypothesis(std::move(indices), roi);
    }
    return Status::Ok();
  }

 private:
  ClusterOptions options_;
};

PERCAS_REGISTER_ANNOTATOR(ClusterExtractor, "ClusterExtractor");

}  // namespace percas::annotators
