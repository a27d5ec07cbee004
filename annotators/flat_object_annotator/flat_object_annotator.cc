#include "cluster_roi.h"
#include "flat_detection.h"
#include "percas/annotator/annotator_spec.h"
#include "percas/plugin.h"
#include "percas/typesystem/plane.h"
#include "support_plane.h"

namespace percas::annotators {

class FlatObjectAnnotator final : public Annotator {
 public:
  static void Declare(AnnotatorSpec<FlatObjectAnnotator>& spec) {
    spec.Doc("Extra hypotheses for objects too flat for 3-D clustering (cutlery, paper): points on "
             "the support plane whose colour differs from the plane's own colour distribution.");
    spec.Reads(View::kCloud).Reads<Plane>().Writes(View::kHypotheses);
    spec.Param("max_height", &FlatObjectAnnotator::max_height_, "points within this of the plane, metres")
        .Range(0.001, 0.1);
    spec.Param("min_distance", &FlatObjectAnnotator::min_distance_,
               "colour distance from the plane's colour model, standard deviations")
        .Range(0.5, 50);
    spec.Param("tolerance", &FlatObjectAnnotator::tolerance_, "neighbour distance · max(1, depth), metres")
        .Range(0.001, 0.5);
    spec.Param("min_points", &FlatObjectAnnotator::min_points_, "smallest flat object, points").Range(1, 1e7);
    spec.Param("max_plane_share", &FlatObjectAnnotator::max_plane_share_,
               "colours covering more than this share of the plane's near points are its texture, "
               "not objects")
        .Range(0.0, 1.0);
    spec.Param("min_shadow_brightness", &FlatObjectAnnotator::min_shadow_brightness_,
               "the plane's colour dimmed to between this share of its brightness and all of it is shadow, "
               "not an object (1 disables)")
        .Range(0.0, 1.0);
  }

  Status Process(Cas& cas) override {
    const Plane* support = FindSupportPlane(cas);
    if (!support) return Status::Ok();
    const PointCloud& cloud = cas.RequireCloud();
    std::vector<char> taken(cloud.size(), 0);
    for (const auto& h : cas.hypotheses()) {
      for (int i : h.indices()) taken[static_cast<std::size_t>(i)] = 1;
    }
    FlatObjectOptions options;
    options.max_height = static_cast<float>(max_height_);
    options.min_distance = static_cast<float>(min_distance_);
    options.tolerance = static_cast<float>(tolerance_);
    options.min_points = static_cast<int>(min_points_);
    options.max_plane_share = static_cast<float>(max_plane_share_);
    options.min_shadow_brightness = static_cast<float>(min_shadow_brightness_);
    for (auto& indices : DetectFlatObjects(cloud, support->coefficients, support->hull, taken, options)) {
      const Roi roi = RoiOf(indices, cloud.width());
      cas.AddHypothesis(std::move(indices), roi);
    }
    return Status::Ok();
  }

 private:
  double max_height_ = 0.02;
  double min_distance_ = 4.0;
  double tolerance_ = 0.015;
  std::int64_t min_points_ = 100;
  double max_plane_share_ = 0.15;
  double min_shadow_brightness_ = 0.3;
};

PERCAS_REGISTER_ANNOTATOR(FlatObjectAnnotator, "FlatObjectAnnotator");

}  // namespace percas::annotators
