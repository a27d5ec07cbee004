#include <Eigen/Geometry>
#include <map>
#include <memory>
#include <tuple>

#include "model_io.h"
#include "percas/annotator/annotator_spec.h"
#include "percas/error.h"
#include "percas/plugin.h"
#include "percas/typesystem/model_recognition.h"
#include "recognition.h"

namespace percas::annotators {

class PsorrAnnotator final : public Annotator {
 public:
  static void Declare(AnnotatorSpec<PsorrAnnotator>& spec) {
    spec.Doc("Recognises models of a PSORR library (`percas model add`) in each hypothesis: decomposes its "
             "oriented points into planes and cylinders, looks pairs of planes up in the library's hash "
             "table, verifies each pose by bounding-box intersection and writes the best as "
             "percas.ModelRecognition (model, score, pose from model to sensor coordinates).");
    spec.Reads(View::kCloud).Reads(View::kNormals).Reads(View::kHypotheses).Writes<ModelRecognition>();
    spec.Param("library", &PsorrAnnotator::library_path_, "model library file written by `percas model add`");
    spec.Param("spacing", &PsorrAnnotator::spacing_, "hypothesis points are thinned to one per cell of this size, metres")
        .Range(0.001, 0.05);
    spec.Param("distance", &PsorrAnnotator::distance_, "inlier distance of a primitive, metres").Range(0.0005, 0.05);
    spec.Param("min_score", &PsorrAnnotator::min_score_, "verification score a recognition needs").Range(0, 1);
    spec.Param("min_points", &PsorrAnnotator::min_points_, "hypotheses with fewer points are skipped").Range(10, 1e9);
  }

  Status Open() override {
    if (library_path_.empty()) return Status::Error("parameter library: no model library given (--set STEP.library=FILE)");
    psorr::RecognitionOptions options;
    options.decompose.distance = distance_;
    options.decompose.min_inliers = 20;
    options.min_score = min_score_;
    try {
      library_ = std::make_unique<psorr::ModelLibrary>(psorr::LoadLibrary(library_path_, options));
    } catch (const Error& e) {
      return Status::Error(std::string("parameter library: ") + e.what());
    }
    if (library_->models().empty()) return Status::Error("parameter library: " + library_path_ + " holds no models");
    return Status::Ok();
  }

  Status Process(Cas& cas) override {
    const PointCloud& cloud = cas.RequireCloud();
    if (!cloud.has_normals()) return Status::Error("the cloud has no normals (put a NormalEstimator first)");
    for (auto& h : cas.hypotheses()) {
      if (static_cast<double>(h.indices().size()) < min_points_) continue;
      // Thinned to one averaged oriented point per cell.
      std::map<std::tuple<long, long, long>, std::tuple<Eigen::Vector3d, Eigen::Vector3d, int>> cells;
      for (int i : h.indices()) {
        const Eigen::Vector3f& p = cloud.positions()[static_cast<std::size_t>(i)];
        const Eigen::Vector3f& n = cloud.normals()[static_cast<std::size_t>(i)];
        if (!p.allFinite() || !n.allFinite()) continue;
        // Eigen vectors are not zeroed by construction: the cell starts explicitly at zero.
        const auto [it, fresh] = cells.try_emplace({std::lround(std::floor(p.x() / spacing_)),
                                                    std::lround(std::floor(p.y() / spacing_)),
                                                    std::lround(std::floor(p.z() / spacing_))},
                                                   Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), 0);
        auto& [ps, ns, count] = it->second;
        ps += p.cast<double>();
        ns += n.cast<double>();
        ++count;
      }
      std::vector<Eigen::Vector3d> points, normals;
      for (const auto& [key, cell] : cells) {
        const auto& [ps, ns, count] = cell;
        if (ns.norm() < 1e-9) continue;
        points.push_back(ps / count);
        normals.push_back(ns.normalized());
      }
      psorr::DecomposeOptions decompose = library_->options().decompose;
      const psorr::PrimitiveGraph scene = psorr::Decompose(points, normals, decompose);
      const auto found = psorr::Recognize(scene, *library_);
      if (found.empty()) continue;
      const psorr::Recognition& best = found.front();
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
  double distance_ = 0.006;
  double min_score_ = 0.1;
  double min_points_ = 200;
  std::unique_ptr<psorr::ModelLibrary> library_;
};

PERCAS_REGISTER_ANNOTATOR(PsorrAnnotator, "PsorrAnnotator");

}  // namespace percas::annotators
