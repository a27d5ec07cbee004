#include "cluster_extraction.h"
#include "percas/annotator/annotator_spec.h"
#include "percas/plugin.h"
#include "percas/typesystem/plane.h"
#include "support_plane.h"

namespace percas::annotators {

class ClusterExtractor final : public Annotator {
 public:
  static void Declare(AnnotatorSpec<ClusterExtractor>& spec) {
    spec.Doc("Object hypotheses: connected clusters of the points above the support plane that "
             "stand on it (mostly over its hull, or touching it near the hull), split at concave "
             "boundaries (touching and stacked objects), without walls that bound the support. Frames "
             "without a support plane get none.");
    spec.Reads(View::kCloud).Reads<Plane>().Writes(View::kHypotheses);
    spec.Param("min_height", &ClusterExtractor::min_height_, "lowest point height above the plane, metres")
        .Range(0.0, 1.0);
    spec.Param("max_height", &ClusterExtractor::max_height_, "highest point height above the plane, metres")
        .Range(0.0, 5.0);
    spec.Param("tolerance", &ClusterExtractor::tolerance_,
               "neighbours closer than tolerance · max(1, depth) metres join one cluster")
        .Range(0.001, 0.5);
    spec.Param("min_points", &ClusterExtractor::min_points_, "smallest hypothesis, points").Range(1, 1e7);
    spec.Param("max_points", &ClusterExtractor::max_points_, "largest hypothesis, points").Range(1, 1e8);
    spec.Param("hull_margin", &ClusterExtractor::hull_margin_,
               "a cluster mostly outside the plane's hull is kept when its base touches the plane and "
               "its centroid is this close to the hull, metres (objects at the edge of the view)")
        .Range(0.0, 2.0);
    spec.Param("split_concave", &ClusterExtractor::split_concave_,
               "split clusters at concave boundaries between surface patches (touching and stacked objects); "
               "needs normals");
    spec.Param("drop_walls", &ClusterExtractor::drop_walls_,
               "drop clusters that are one vertical plane bounding the support (walls, backsplashes, cupboard "
               "sides: no support points beyond them)");
    spec.Param("patch_size", &ClusterExtractor::patch_size_,
               "side of the surface patches whose normals decide convexity, metres")
        .Range(0.005, 0.2);
    spec.Param("concavity_tolerance", &ClusterExtractor::concavity_tolerance_,
               "concave connections whose normals differ by less than this still join, degrees")
        .Range(0.0, 90.0);
    spec.Param("min_segment_points", &ClusterExtractor::min_segment_points_,
               "parts smaller than this join the neighbouring part they touch most, points")
        .Range(1, 1e7);
  }

  Status Open() override {
    if (min_height_ >= max_height_) return Status::Error("min_height must be below max_height");
    if (min_points_ > max_points_) return Status::Error("min_points is above max_points");
    return Status::Ok();
  }

  Status Process(Cas& cas) override {
    const Plane* support = FindSupportPlane(cas);
    if (!support) return Status::Ok();  // nothing to stand on: no hypotheses, not an error
    ClusterOptions options;
    options.min_height = static_cast<float>(min_height_);
    options.max_height = static_cast<float>(max_height_);
    options.tolerance = static_cast<float>(tolerance_);
    options.min_points = static_cast<int>(min_points_);
    options.max_points = static_cast<int>(max_points_);
    options.hull_margin = static_cast<float>(hull_margin_);
    options.split_concave = split_concave_;
    options.drop_walls = drop_walls_;
    options.convexity.patch_size = static_cast<float>(patch_size_);
    options.convexity.concavity_tolerance_deg = static_cast<float>(concavity_tolerance_);
    options.convexity.min_segment_points = static_cast<int>(min_segment_points_);
    options.convexity.tolerance = options.tolerance;
    const PointCloud& cloud = cas.RequireCloud();
    for (auto& indices : ExtractClusters(cloud, support->coefficients, support->hull, options)) {
      const Roi roi = cloud.organized() ? RoiOf(indices, cloud.width()) : Roi{};
      cas.AddHypothesis(std::move(indices), roi);
    }
    return Status::Ok();
  }

 private:
  double min_height_ = 0.012;
  double max_height_ = 0.6;
  double tolerance_ = 0.015;
  std::int64_t min_points_ = 100;
  std::int64_t max_points_ = 500000;
  double hull_margin_ = 0.1;
  bool split_concave_ = true;
  bool drop_walls_ = true;
  double patch_size_ = 0.015;
  double concavity_tolerance_ = 35.0;
  std::int64_t min_segment_points_ = 300;
};

PERCAS_REGISTER_ANNOTATOR(ClusterExtractor, "ClusterExtractor");

}  // namespace percas::annotators
