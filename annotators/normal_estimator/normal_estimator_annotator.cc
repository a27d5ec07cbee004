#include "normal_estimation.h"
#include "percas/annotator/annotator_spec.h"
#include "percas/plugin.h"

namespace percas::annotators {

class NormalEstimator final : public Annotator {
 public:
  static void Declare(AnnotatorSpec<NormalEstimator>& spec) {
    spec.Doc("Per-point surface normals towards the sensor: box-filtered gradients on organized clouds, "
             "k nearest neighbours otherwise (which also writes the 'curvature' point attribute).");
    spec.Reads(View::kCloud).Writes(View::kNormals);
    spec.Options(&NormalEstimator::options_);
  }

  Status Process(Cas& cas) override {
    EstimateNormals(cas.RequireCloud(), options_);
    return Status::Ok();
  }

 private:
  NormalEstimationOptions options_;
};

PERCAS_REGISTER_ANNOTATOR(NormalEstimator, "NormalEstimator");

}  // namespace percas::annotators
