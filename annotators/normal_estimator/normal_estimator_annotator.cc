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
    spec.Param("max_depth_change_factor", &NormalEstimator::max_depth_change_factor_,
               "organized: relative depth jump that stops smoothing across an edge")
        .Range(0.001, 1.0);
    spec.Param("smoothing_size", &NormalEstimator::smoothing_size_, "organized: smoothing window, pixels")
        .Range(1.0, 100.0);
    spec.Param("organized_method", &NormalEstimator::organized_method_,
               "organized: box_gradient (ours, fast, multi-threaded) or pcl (PCL's integral images)")
        .OneOf({"box_gradient", "pcl"});
    spec.Param("k_neighbours", &NormalEstimator::k_neighbours_, "unorganized: neighbours per point").Range(3, 200);
  }

  Status Process(Cas& cas) override {
    NormalEstimationOptions options;
    options.max_depth_change_factor = static_cast<float>(max_depth_change_factor_);
    options.smoothing_size = static_cast<float>(smoothing_size_);
    options.k_neighbours = static_cast<int>(k_neighbours_);
    options.organized_method =
        organized_method_ == "pcl" ? OrganizedNormalMethod::kPcl : OrganizedNormalMethod::kBoxGradient;
    EstimateNormals(cas.RequireCloud(), options);
    return Status::Ok();
  }

 private:
  double max_depth_change_factor_ = 0.02;
  double smoothing_size_ = 10.0;
  std::int64_t k_neighbours_ = 20;
  std::string organized_method_ = "box_gradient";
};

PERCAS_REGISTER_ANNOTATOR(NormalEstimator, "NormalEstimator");

}  // namespace percas::annotators
