#include "percas/annotator/annotator_spec.h"
#include "percas/error.h"
#include "percas/plugin.h"
#include "percas/typesystem/semantic_location.h"
#include "percas/world/semantic_map.h"

namespace percas::annotators {

class SemanticLocationAnnotator final : public Annotator {
 public:
  static void Declare(AnnotatorSpec<SemanticLocationAnnotator>& spec) {
    spec.Doc("Names the semantic-map region (table, counter, shelf, ...) that contains each "
             "hypothesis' centroid in the world frame (percas.SemanticLocation). Needs the camera "
             "pose: frames without one get no locations.");
    spec.Reads(View::kCloud).Reads(View::kHypotheses).ReadsOptional(View::kCameraPose).Writes<SemanticLocation>();
    spec.Attribute("location", "percas.SemanticLocation.location", "the semantic-map region holding the object");
    spec.Param("map", &SemanticLocationAnnotator::map_path_,
               "semantic map YAML file (relative paths are taken from the working directory)");
    spec.Param("margin", &SemanticLocationAnnotator::margin_,
               "regions are grown by this many metres on every side").Range(0.0, 1.0);
  }

  Status Open() override {
    if (map_path_.empty()) return Status::Error("parameter map: no semantic map file given (in a pipeline: --set STEP.map=FILE)");
    try {
      map_ = LoadSemanticMap(map_path_);
    } catch (const Error& e) {
      return Status::Error(e.what());
    }
    return Status::Ok();
  }

  Status Process(Cas& cas) override {
    if (!cas.camera_to_world()) return Status::Ok();
    const PointCloud& cloud = cas.RequireCloud();
    const Eigen::Isometry3d& to_world = *cas.camera_to_world();
    for (auto& h : cas.hypotheses()) {
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      int n = 0;
      for (int i : h.indices()) {
        const auto& p = cloud.positions()[i];
        if (!PointCloud::IsValid(p)) continue;
        sum += p.cast<double>();
        ++n;
      }
      if (n == 0) continue;
      const Eigen::Vector3d world = to_world * (sum / n);
      const SemanticRegion* region = map_.Locate(world, margin_);
      if (!region) continue;
      SemanticLocation location;
      location.location = region->name;
      location.position_world = world;
      cas.Annotate(h, std::move(location), 1.0f);
    }
    return Status::Ok();
  }

 private:
  std::string map_path_;
  double margin_ = 0.02;
  SemanticMap map_;
};

PERCAS_REGISTER_ANNOTATOR(SemanticLocationAnnotator, "SemanticLocationAnnotator");

}  // namespace percas::annotators
