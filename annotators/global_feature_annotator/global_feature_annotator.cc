#include "global_descriptors.h"
#include "percas/annotator/annotator_spec.h"
#include "percas/plugin.h"

namespace percas::annotators {

class GlobalFeatureAnnotator final : public Annotator {
 public:
  static void Declare(AnnotatorSpec<GlobalFeatureAnnotator>& spec) {
    spec.Doc("One PCL global shape descriptor per hypothesis (percas.GlobalDescriptor): VFH from "
             "points and normals, or ESF from points alone.");
    spec.Reads(View::kCloud).Reads(View::kNormals).Reads(View::kHypotheses).Writes<GlobalDescriptor>();
    spec.Options(&GlobalFeatureAnnotator::options_);
  }

  Status Process(Cas& cas) override {
    const PointCloud& cloud = cas.RequireCloud();
    for (auto& h : cas.hypotheses()) {
      std::vector<float> histogram = ComputeGlobalDescriptor(cloud, h.indices(), options_);
      if (histogram.empty()) continue;
      GlobalDescriptor descriptor;
      descriptor.method = options_.method;
      const auto bins = static_cast<std::int64_t>(histogram.size());
      descriptor.histogram = NumericArray::FromVector(histogram, {bins});
      cas.Annotate(h, std::move(descriptor), 1.0f);
    }
    return Status::Ok();
  }

 private:
  GlobalDescriptorOptions options_;
};

PERCAS_REGISTER_ANNOTATOR(GlobalFeatureAnnotator, "GlobalFeatureAnnotator");

}  // namespace percas::annotators
