#include <Eigen/Geometry>
#include <memory>

#include "model_io.h"
#include "percas/annotator/annotator_spec.h"
#include "percas/error.h"
#include "percas/plugin.h"
#include "percas/typesystem/model_recognition.h"
#include "recognition.h"
#include "segment_recognition.h"

namespace percas::annotators {

class PsorrAnnotator final : public Annotator {
 public:
  static void Declare(AnnotatorSpec<PsorrAnnotator>& spec) {
    spec.Doc("Recognises models of a PSORR library (`percas model add`) in each hypothesis: decomposes its "
             "oriented points into planes and cylinders, looks pairs of planes up in the library's hash "
             "table, verifies each pose by bounding-box intersection and writes the best as "
             "percas.ModelRecognition (model, score, pose from model to sensor coordinates).");
    spec.Reads(View::kCloud).Reads(View::kNormals).Reads(View::kHypotheses).Writes<ModelRecognition>();
    spec.Attribute("model", "percas.ModelRecognition.model", "the library model it was recognised as");
    // The model's pose as numbers, for `examine` (docs/queries.md): in the
    // sensor frame of the sighting that the provenance names.
    spec.NumericAttribute("model_position", "percas.ModelRecognition.position",
                          "the model origin x, y, z in the sensor frame of that sighting, metres");
    spec.NumericAttribute("model_orientation", "percas.ModelRecognition.orientation",
                          "the model axes as a unit quaternion qx, qy, qz, qw in that sensor frame");
    spec.Param("library", &PsorrAnnotator::library_path_, "model library file written by `percas model add`");
    spec.Param("spacing", &PsorrAnnotator::spacing_, "hypothesis points are thinned to one per cell of this size, metres")
        .Range(0.001, 0.05);
    spec.Param("min_points", &PsorrAnnotator::min_points_, "hypotheses with fewer points are skipped").Range(10, 1e9);
    spec.Options(&PsorrAnnotator::options_);
  }

  Status Open() override {
    if (library_path_.empty()) return Status::Error("parameter library: no model library given (--set STEP.library=FILE)");
    try {
      library_ = std::make_unique<psorr::ModelLibrary>(psorr::LoadLibrary(library_path_, options_));
    } catch (const Error& e) {
      return Status::Error(std::string("parameter library: ") + e.what());
    }
    if (library_->models().empty()) return Status::Error("parameter library: " + library_path_ + " holds no models");
    return Status::Ok();
  }

  Status Process(Cas& cas) override {
    const PointCloud& cloud = cas.RequireCloud();
    if (!cloud.has_normals()) return Status::Error("the cloud has no normals (put a NormalEstimator first)");
    const psorr::SensorView view(cloud.positions());
    for (auto& h : cas.hypotheses()) {
      if (static_cast<std::int64_t>(h.indices().size()) < min_points_) continue;
      std::vector<Eigen::Vector3d> points, normals;
      points.reserve(h.indices().size());
      normals.reserve(h.indices().size());
      for (int i : h.indices()) {
        points.push_back(cloud.positions()[static_cast<std::size_t>(i)].cast<double>());
        normals.push_back(cloud.normals()[static_cast<std::size_t>(i)].cast<double>());
      }
      const psorr::OrientedPointSet thinned = psorr::ThinToCells(points, &normals, spacing_);
      const psorr::SegmentRecognition recognised = psorr::RecognizeSegment(thinned, *library_, &view);
      if (!recognised.best) continue;
      const psorr::Recognition& best = *recognised.best;
      ModelRecognition r;
      r.model = best.name;
      r.score = best.score;
      r.position = best.pose.translation();
      const Eigen::Quaterniond q(best.pose.linear());
      r.orientation = Eigen::Vector4d(q.x(), q.y(), q.z(), q.w());
      cas.Annotate(h, std::move(r), static_cast<float>(std::min(1.0, best.score)));
    }
    return Status::Ok();
  }

 private:
  std::string library_path_;
  double spacing_ = 0.005;
  std::int64_t min_points_ = 200;
  psorr::RecognitionOptions options_;
  std::unique_ptr<psorr::ModelLibrary> library_;
};

PERCAS_REGISTER_ANNOTATOR(PsorrAnnotator, "PsorrAnnotator");

}  // namespace percas::annotators
