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
    spec.Param("method", &GlobalFeatureAnnotator::method_, "which descriptor").OneOf({"vfh", "esf"});
    spec.Param("max_points", &GlobalFeatureAnnotator::max_points_,
               "hypotheses with more points are evenly subsampled to this many").Range(10, 1000000);
  }

  Status Process(Cas& cas) override {
    GlobalDescriptorOptions options;
    options.method = method_ == "esf" ? GlobalDescriptorMethod::kEsf : GlobalDescriptorMethod::kVfh;
    options.max_points = static_cast<int>(max_points_);
    const PointCloud& cloud = cas.RequireCloud();
    for (auto& h : cas.hypotheses()) {
      std::vector<float> histogram = ComputeGlobalDescriptor(cloud, h.indices(), options);
      if (histogram.empty()) continue;
      GlobalDescriptor descriptor;
      descriptor.method = options.method;
      const auto bins = static_cast<std::int64_t>(histogram.size());
      descriptor.histogram = NumericArray::FromVector(histogram, {bins});
      cas.Annotate(h, std::move(descriptor), 1.0f);
    }
    return Status::Ok();
  }

 private:
  std::string method_ = "vfh";
  std::int64_t max_points_ = 1500;
};

PERCAS_REGISTER_ANNOTATOR(GlobalFeatureAnnotator, "GlobalFeatureAnnotator");

}  // namespace percas::annotators
