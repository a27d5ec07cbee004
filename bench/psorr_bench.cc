// PSORR against PCL's ObjRecRANSAC, side by side in one run: the same
// generated scenes (model objects resting on random faces among
// distractors, partial views and occlusion), the same model points, the
// same scene points and normals. Reports per method the recognition rate
// (right model, pose within 1 cm and 10° up to the model's symmetries),
// false detections, hypotheses, verification time per hypothesis and time
// per scene, and the ratios. `--real-scene` and `--real-model` run both on
// a real cloud (e.g. the milk carton) as well.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <map>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "psorr/model_io.h"
#include "normal_estimator/normal_estimation.h"
#include "orr_baseline.h"
#include "percas/error.h"
#include "percas/io/obj_io.h"
#include "percas/io/pcd_io.h"
#include "percentile.h"
#include "psorr/point_grid.h"
#include "psorr/primitive_decomposition.h"
#include "psorr/recognition.h"
#include "psorr/segment_recognition.h"
#include "percas/synth/scene_generator.h"

using namespace percas;
namespace psorr = percas::annotators::psorr;

namespace {

using Clock = std::chrono::steady_clock;
using percas::bench::Percentile;

double Seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

double RotationAngle(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return std::acos(std::clamp(((a.transpose() * b).trace() - 1) / 2, -1.0, 1.0));
}

struct BenchModel {
  std::string name;
  psorr::OrientedPointSet points;       // what both methods are given
  std::vector<Eigen::Matrix3d> symmetries;  // rotations about the origin that map the model onto itself
};

// The model's symmetries, as rotations about its origin (the bounding-box
// centre): the half turns about its axes under which its surface lands on
// itself (90 % of it within 6 mm), and every turn about an axis when all
// 5° steps do (a can's spin), with the half turns across it.
std::vector<Eigen::Matrix3d> Symmetries(const TriangleMesh& mesh) {
  // Sparse points turned, measured against dense ones: the sampling's own
  // gaps (half the spacing) stay well below the tolerance.
  const psorr::OrientedPointSet dense = psorr::SampleMesh(mesh, 0.0015, 3);
  const psorr::OrientedPointSet sparse = psorr::SampleMesh(mesh, 0.006, 4);
  const double cell = 0.01;
  std::vector<int> all(dense.points.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  const psorr::PointGrid grid(dense.points, all, cell);
  // How far 90 % of the turned surface lies from the surface: a small
  // off-centre part (a boss) must land too.
  const auto surface_gap = [&](const Eigen::Matrix3d& r) {
    std::vector<double> d;
    for (const Eigen::Vector3d& p : sparse.points) {
      const Eigen::Vector3d q = r * p;
      double best = 1.5 * cell;
      grid.ForNeighbours(q, [&](int j) { best = std::min(best, (dense.points[static_cast<std::size_t>(j)] - q).norm()); });
      d.push_back(best);
    }
    return Percentile(d, 0.9);
  };
  const auto turn = [](int axis, double degrees) {
    return Eigen::AngleAxisd(degrees * std::numbers::pi / 180, Eigen::Vector3d::Unit(axis)).toRotationMatrix();
  };
  // The pose criterion allows 1 cm: a turn that moves the surface onto
  // itself within 6 mm cannot be told apart at that tolerance (the scanned
  // YCB cracker box is 3-6 mm off its own half turns).
  const double tolerance = 0.006;
  std::vector<Eigen::Matrix3d> base{Eigen::Matrix3d::Identity()};
  for (int axis = 0; axis < 3; ++axis) {
    if (surface_gap(turn(axis, 180)) < tolerance) base.push_back(turn(axis, 180));
  }
  std::vector<Eigen::Matrix3d> out = base;
  for (int axis = 0; axis < 3; ++axis) {
    bool spins = true;
    for (int step = 1; step < 72 && spins; ++step) spins = surface_gap(turn(axis, step * 5)) < tolerance;
    if (!spins) continue;
    for (int step = 1; step < 72; ++step) {
      for (const auto& b : base) out.push_back(turn(axis, step * 5) * b);
    }
  }
  if (std::getenv("PERCAS_BENCH_VERBOSE")) {
    std::printf("  half turns: %.2f %.2f %.2f mm; 45 deg turns: %.2f %.2f %.2f mm\n", 1000 * surface_gap(turn(0, 180)),
                1000 * surface_gap(turn(1, 180)), 1000 * surface_gap(turn(2, 180)), 1000 * surface_gap(turn(0, 45)),
                1000 * surface_gap(turn(1, 45)), 1000 * surface_gap(turn(2, 45)));
  }
  return out;
}

struct PoseError {
  double translation = 1e9;  // metres, model origin
  double rotation_deg = 1e9; // the smallest over the model's symmetries
};

PoseError ErrorOf(const Eigen::Isometry3d& estimate, const Eigen::Isometry3d& truth, const BenchModel& model) {
  PoseError e;
  e.translation = (estimate.translation() - truth.translation()).norm();
  for (const auto& s : model.symmetries) {
    e.rotation_deg = std::min(e.rotation_deg, RotationAngle(truth.linear() * s, estimate.linear()) * 180 / std::numbers::pi);
  }
  return e;
}

struct Detection {
  std::string model;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
};

struct MethodTally {
  std::string name;
  int instances = 0, recognised = 0, recognised_loose = 0, occluded_instances = 0, occluded_recognised = 0, false_detections = 0;
  std::vector<double> ms, hypotheses, verified;
  double verify_seconds = 0, verified_total = 0;
  std::vector<double> translation_mm, rotation_deg;  // of the recognised
  std::map<std::string, std::pair<int, int>> per_model;  // recognised, instances
};

// For each truth instance with at least min_points visible, the detection
// matched to it (right model, pose within the bounds; each detection used
// once), or −1; instances too little visible get −2.
std::vector<int> Match(const std::vector<Detection>& found, const std::vector<synth::ModelTruth>& truth,
                       const std::map<std::string, BenchModel>& models, int min_points, double max_translation,
                       double max_rotation_deg) {
  std::vector<int> matched(truth.size(), -2);
  std::vector<bool> used(found.size(), false);
  for (std::size_t k = 0; k < truth.size(); ++k) {
    const synth::ModelTruth& t = truth[k];
    if (t.visible_points < min_points) continue;
    matched[k] = -1;
    for (std::size_t d = 0; d < found.size(); ++d) {
      if (used[d] || found[d].model != t.spec.model.name) continue;
      const PoseError e = ErrorOf(found[d].pose, t.model_to_camera, models.at(t.spec.model.name));
      if (e.translation <= max_translation && e.rotation_deg <= max_rotation_deg) {
        used[d] = true;
        matched[k] = static_cast<int>(d);
        break;
      }
    }
  }
  return matched;
}

// Scores detections against the visible truth instances: right model, pose
// within 1 cm and 10° (and, looser, 2 cm and 15°: found, if coarsely).
void Score(const std::vector<Detection>& found, const std::vector<synth::ModelTruth>& truth,
           const std::map<std::string, BenchModel>& models, int min_points, MethodTally& tally) {
  const std::vector<int> matched = Match(found, truth, models, min_points, 0.01, 10);
  const bool verbose = std::getenv("PERCAS_BENCH_VERBOSE") != nullptr;
  std::vector<bool> used(found.size(), false);
  for (std::size_t k = 0; k < truth.size(); ++k) {
    if (matched[k] == -2) continue;
    const synth::ModelTruth& t = truth[k];
    const bool occluded = t.visible_fraction < 0.9;
    ++tally.instances;
    ++tally.per_model[t.spec.model.name].second;
    tally.occluded_instances += occluded;
    if (matched[k] < 0) {
      if (verbose) {
        std::printf("  %s missed %s %s (%lld points, %.2f visible)\n", tally.name.c_str(), t.spec.model.name.c_str(), t.spec.id.c_str(),
                    static_cast<long long>(t.visible_points), t.visible_fraction);
      }
      continue;
    }
    used[static_cast<std::size_t>(matched[k])] = true;
    const PoseError e = ErrorOf(found[static_cast<std::size_t>(matched[k])].pose, t.model_to_camera, models.at(t.spec.model.name));
    ++tally.recognised;
    ++tally.per_model[t.spec.model.name].first;
    tally.occluded_recognised += occluded;
    tally.translation_mm.push_back(e.translation * 1000);
    tally.rotation_deg.push_back(e.rotation_deg);
  }
  for (bool u : used) tally.false_detections += !u;
  for (int d : Match(found, truth, models, min_points, 0.02, 15)) tally.recognised_loose += d >= 0;
  if (verbose) {
    // Each false detection, with how far it is from the instances of its model.
    for (std::size_t d = 0; d < found.size(); ++d) {
      if (used[d]) continue;
      std::printf("  %s false %s at %.3f %.3f %.3f\n", tally.name.c_str(), found[d].model.c_str(), found[d].pose.translation().x(),
                  found[d].pose.translation().y(), found[d].pose.translation().z());
      for (const synth::ModelTruth& t : truth) {
        if (found[d].model != t.spec.model.name) continue;
        const PoseError e = ErrorOf(found[d].pose, t.model_to_camera, models.at(t.spec.model.name));
        std::printf("    %.1f mm, %.1f deg from %s (%lld points visible)\n", e.translation * 1000, e.rotation_deg, t.spec.id.c_str(),
                    static_cast<long long>(t.visible_points));
      }
    }
  }
}

struct ScenePoints {
  std::vector<Eigen::Vector3d> points, normals;
  std::vector<Eigen::Vector3d> everything;  // all measured points, table and floor included
};

// A cloud's points with the project's normals: every measured point in
// `everything`, and those that `keep(i)` selects and that have a normal in
// `points` and `normals`.
template <class Keep>
ScenePoints CollectPoints(PointCloud& cloud, Keep keep) {
  annotators::NormalEstimationOptions options;
  annotators::EstimateNormals(cloud, options);
  ScenePoints out;
  for (std::size_t i = 0; i < cloud.positions().size(); ++i) {
    const Eigen::Vector3f& p = cloud.positions()[i];
    if (!p.allFinite()) continue;
    out.everything.push_back(p.cast<double>());
    const Eigen::Vector3f& n = cloud.normals()[i];
    if (!keep(i) || !n.allFinite()) continue;
    out.points.push_back(p.cast<double>());
    out.normals.push_back(n.cast<double>());
  }
  return out;
}

// The object points of a frame (table and floor removed by the renderer's
// labels, so that both methods get the same input and only recognition is
// measured) with the project's normals.
ScenePoints ObjectPoints(synth::RenderedFrame& frame) {
  const auto* labels = reinterpret_cast<const std::uint16_t*>(frame.labels.data());
  return CollectPoints(frame.cloud, [&](std::size_t i) { return labels[i] >= synth::kFirstObjectLabel; });
}

struct PsorrRun {
  std::vector<Detection> found;
  psorr::RecognitionStats stats;
  double seconds = 0, decompose_seconds = 0;
};

// PSORR as the pipeline runs it: on each object segment (points linked
// within 1.5 cm, as the cluster step gives them), the best recognition of each.
PsorrRun RunPsorr(const ScenePoints& scene, const psorr::ModelLibrary& library, double spacing, int min_segment) {
  PsorrRun run;
  const auto start = Clock::now();
  const psorr::OrientedPointSet thinned = psorr::ThinToCells(scene.points, &scene.normals, spacing);
  const psorr::SensorView view(scene.everything);
  std::vector<int> all(thinned.points.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  for (const std::vector<int>& segment : psorr::ConnectedComponents(all, thinned.points, 0.015)) {
    if (static_cast<int>(segment.size()) < min_segment) continue;
    psorr::OrientedPointSet part;
    for (int i : segment) {
      part.points.push_back(thinned.points[static_cast<std::size_t>(i)]);
      part.normals.push_back(thinned.normals[static_cast<std::size_t>(i)]);
    }
    const psorr::SegmentRecognition recognised = psorr::RecognizeSegment(part, library, &view);  // as the annotator
    run.decompose_seconds += recognised.decompose_seconds;
    run.stats.matches += recognised.stats.matches;
    run.stats.hypotheses += recognised.stats.hypotheses;
    run.stats.cylinder_hypotheses += recognised.stats.cylinder_hypotheses;
    run.stats.verify_seconds += recognised.stats.verify_seconds;
    if (recognised.best) run.found.push_back({recognised.best->name, recognised.best->pose});
  }
  run.seconds = Seconds(start, Clock::now());
  return run;
}

std::string Row(const MethodTally& t, int scenes) {
  char line[512];
  const double rate = t.instances ? static_cast<double>(t.recognised) / t.instances : 0;
  const double occluded = t.occluded_instances ? static_cast<double>(t.occluded_recognised) / t.occluded_instances : 0;
  const double us_per = t.verified_total > 0 ? 1e6 * t.verify_seconds / t.verified_total : 0;
  const double loose = t.instances ? static_cast<double>(t.recognised_loose) / t.instances : 0;
  std::snprintf(line, sizeof line,
                "| %-13s | %3d/%3d = %.3f | %.3f | %2d/%2d = %.3f | %5.2f | %9.0f | %8.0f | %9.2f | %7.1f | %7.1f | %4.1f / %4.1f |",
                t.name.c_str(), t.recognised, t.instances, rate, loose, t.occluded_recognised, t.occluded_instances, occluded,
                static_cast<double>(t.false_detections) / std::max(1, scenes), Percentile(t.hypotheses, 0.5),
                Percentile(t.verified, 0.5), us_per, Percentile(t.ms, 0.5), Percentile(t.ms, 0.9),
                Percentile(t.translation_mm, 0.5), Percentile(t.rotation_deg, 0.5));
  return line;
}

// The points off the large planes (RANSAC on 5 mm cells, 1 cm; each
// plane holding at least 15 % of the cells left, three at most): the
// objects on a table, with the floor and a wall gone too. The largest plane
// need not be the table (the floor often is larger).
ScenePoints OffLargePlanes(PointCloud& cloud) {
  ScenePoints out = CollectPoints(cloud, [](std::size_t) { return true; });
  std::mt19937 rng(5);
  for (int plane = 0; plane < 3; ++plane) {
    const psorr::OrientedPointSet cells = psorr::ThinToCells(out.points, nullptr, 0.005);
    if (cells.points.size() < 3) break;
    Eigen::Vector4d best(0, 0, 1, 0);
    std::size_t best_count = 0;
    std::uniform_int_distribution<std::size_t> pick(0, cells.points.size() - 1);
    for (int iteration = 0; iteration < 300; ++iteration) {
      const Eigen::Vector3d a = cells.points[pick(rng)], b = cells.points[pick(rng)], c = cells.points[pick(rng)];
      Eigen::Vector3d n = (b - a).cross(c - a);
      if (n.norm() < 1e-9) continue;
      n.normalize();
      std::size_t count = 0;
      for (const auto& p : cells.points) count += std::abs(n.dot(p - a)) < 0.01;
      if (count > best_count) best_count = count, best = Eigen::Vector4d(n.x(), n.y(), n.z(), -n.dot(a));
    }
    if (best_count < 0.15 * static_cast<double>(cells.points.size())) break;
    ScenePoints kept;
    kept.everything = std::move(out.everything);
    for (std::size_t i = 0; i < out.points.size(); ++i) {
      if (std::abs(best.head<3>().dot(out.points[i]) + best[3]) > 0.01) {
        kept.points.push_back(out.points[i]);
        kept.normals.push_back(out.normals[i]);
      }
    }
    out = std::move(kept);
  }
  return out;
}

void PrintDetections(const char* method, const std::vector<Detection>& found, const Eigen::Isometry3d* truth,
                     const BenchModel& model) {
  for (const Detection& d : found) {
    const Eigen::Quaterniond q(d.pose.linear());
    std::printf("  %s: %s at [%.4f, %.4f, %.4f] orientation [%.4f, %.4f, %.4f, %.4f]", method, d.model.c_str(), d.pose.translation().x(),
                d.pose.translation().y(), d.pose.translation().z(), q.x(), q.y(), q.z(), q.w());
    if (truth) {
      const PoseError e = ErrorOf(d.pose, *truth, model);
      std::printf(" — %.1f mm, %.1f° from the given pose", e.translation * 1000, e.rotation_deg);
    }
    std::printf("\n");
  }
  if (found.empty()) std::printf("  %s: nothing\n", method);
}


// What the command line sets.
struct Settings {
  int scenes = 50, width = 640, height = 480, min_points = 150, min_segment = 40;
  std::uint64_t seed = 1000;
  double spacing = 0.005, model_spacing = 0.004;
  std::string data = std::string(PERCAS_SOURCE_DIR) + "/../shared/data";
  std::string real_scene, real_model;
  std::vector<double> real_truth;
  bool no_ycb = false, skip_orr = false, orr_per_segment = false;
  bench::OrrOptions orr;
  synth::ModelSceneOptions options;
  psorr::RecognitionOptions recognition;
  std::string only;
};

void AddOptions(CLI::App& app, Settings& s) {
  app.add_option("--scenes", s.scenes, "generated scenes")->check(CLI::Range(1, 100000))->capture_default_str();
  app.add_option("--seed", s.seed, "first scene's seed")->capture_default_str();
  app.add_option("--width", s.width, "image width")->capture_default_str();
  app.add_option("--height", s.height, "image height")->capture_default_str();
  app.add_option("--min-points", s.min_points, "model instances with fewer visible points are not counted")->capture_default_str();
  app.add_option("--min-segment", s.min_segment, "PSORR: segments with fewer thinned points are skipped")->capture_default_str();
  app.add_option("--spacing", s.spacing, "PSORR: scene points thinned to one per cell of this size, metres")->capture_default_str();
  app.add_option("--model-spacing", s.model_spacing, "model meshes sampled at this spacing, metres")->capture_default_str();
  app.add_option("--data", s.data, "shared data folder (YCB meshes under models/ycb)")->capture_default_str();
  app.add_flag("--no-ycb", s.no_ycb, "only the built-in workpieces");
  app.add_option("--only", s.only, "only this model in the catalogue");
  app.add_option("--max-models", s.options.max_models, "model objects per scene, at most")->capture_default_str();
  app.add_option("--min-distractors", s.options.min_distractors, "distractors per scene, at least")->capture_default_str();
  app.add_option("--max-distractors", s.options.max_distractors, "distractors per scene, at most")->capture_default_str();
  app.add_option("--min-score", s.recognition.min_score, "PSORR: model share a recognition needs")->capture_default_str();
  app.add_option("--min-scene-share", s.recognition.min_scene_share, "PSORR: scene share a recognition needs")->capture_default_str();
  app.add_option("--min-point-share", s.recognition.min_point_share, "PSORR: share of segment points on the model")->capture_default_str();
  app.add_flag("--skip-orr", s.skip_orr, "PSORR only");
  app.add_flag("--orr-per-segment", s.orr_per_segment,
               "ObjRecRANSAC on each segment PSORR gets (the best detection of each) instead of the whole scene; "
               "set --orr-object-size to about 0.5 then");
  app.add_option("--orr-pair-width", s.orr.pair_width, "ObjRecRANSAC pair width, metres")->capture_default_str();
  app.add_option("--orr-voxel", s.orr.voxel_size, "ObjRecRANSAC voxel size, metres")->capture_default_str();
  app.add_option("--orr-visibility", s.orr.visibility, "ObjRecRANSAC visibility")->capture_default_str();
  app.add_option("--orr-object-size", s.orr.relative_object_size, "ObjRecRANSAC relative object size")->capture_default_str();
  app.add_option("--orr-unit-scale", s.orr.unit_scale, "ObjRecRANSAC gets coordinates times this (1000: millimetres)")->capture_default_str();
  app.add_option("--orr-success", s.orr.success_probability, "ObjRecRANSAC success probability")->capture_default_str();
  app.add_option("--real-scene", s.real_scene, "run both on this PCD scene instead (its large planes removed)");
  app.add_option("--real-model", s.real_model, "with --real-scene: the model (.pcd cloud or .obj mesh)");
  app.add_option("--real-truth", s.real_truth, "with --real-scene: the model's pose in it, x y z qx qy qz qw, to score against")
      ->expected(7);
}

// One real scene and one model, through both methods.
int RunRealScene(const Settings& s) {
  if (s.real_model.empty()) {
    std::fprintf(stderr, "--real-scene needs --real-model\n");
    return 2;
  }
  try {
    BenchModel model;
    model.name = std::filesystem::path(s.real_model).stem().string();
    model.points = psorr::LoadModelFile(s.real_model, s.model_spacing);
    // A mesh's symmetries are found as for the generated scenes; a cloud's are not known.
    const std::string ext = std::filesystem::path(s.real_model).extension().string();
    model.symmetries = ext == ".obj" ? Symmetries(ReadObj(s.real_model)) : std::vector<Eigen::Matrix3d>{Eigen::Matrix3d::Identity()};
    psorr::ModelLibrary library(s.recognition);
    library.Add(model.name, model.points.points, model.points.normals);
    bench::OrrBaseline baseline(s.orr);
    if (!s.skip_orr && !baseline.AddModel(model.name, model.points.points, model.points.normals)) {
      std::fprintf(stderr, "ObjRecRANSAC refused model %s\n", s.real_model.c_str());
      return 1;
    }
    PointCloud cloud = ReadPcd(s.real_scene);
    const ScenePoints scene = OffLargePlanes(cloud);
    Eigen::Isometry3d truth = Eigen::Isometry3d::Identity();
    if (s.real_truth.size() == 7) {
      truth.linear() = Eigen::Quaterniond(s.real_truth[6], s.real_truth[3], s.real_truth[4], s.real_truth[5]).normalized().toRotationMatrix();
      truth.translation() = Eigen::Vector3d(s.real_truth[0], s.real_truth[1], s.real_truth[2]);
    }
    std::printf("%s: %zu points off the large planes; model %s: %zu points\n", s.real_scene.c_str(), scene.points.size(),
                s.real_model.c_str(), model.points.points.size());
    for (int round = 0; round < 2; ++round) {  // the first warms up
      const PsorrRun p = RunPsorr(scene, library, s.spacing, s.min_segment);
      bench::OrrResult o;
      if (!s.skip_orr) o = baseline.Recognize(scene.points, scene.normals);
      if (round == 0) continue;
      std::printf("PSORR: %.1f ms, %zu hypotheses\n", p.seconds * 1000, p.stats.hypotheses);
      PrintDetections("PSORR", p.found, s.real_truth.size() == 7 ? &truth : nullptr, model);
      if (!s.skip_orr) {
        std::vector<Detection> found;
        for (const auto& d : o.found) found.push_back({d.model, d.pose});
        std::printf("ObjRecRANSAC: %.1f ms, %zu hypotheses\n", o.total_seconds * 1000, o.hypotheses);
        PrintDetections("ObjRecRANSAC", found, s.real_truth.size() == 7 ? &truth : nullptr, model);
      }
    }
  } catch (const Error& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}

// The catalogue: workpieces, and the YCB meshes when the data is there;
// empty after a message when --only names no model.
std::vector<synth::CatalogueModel> Catalogue(const Settings& s) {
  std::vector<synth::CatalogueModel> catalogue = synth::Workpieces();
  const std::pair<const char*, const char*> ycb[] = {{"cracker_box", "YcbCrackerBox"}, {"gelatin_box", "YcbGelatinBox"},
                                                     {"master_chef_can", "YcbMasterChefCan"}, {"potted_meat_can", "YcbPottedMeatCan"},
                                                     {"mustard_bottle", "YcbMustardBottle"}};
  if (!s.no_ycb) {
    for (const auto& [name, folder] : ycb) {
      const std::string path = s.data + "/models/ycb/" + folder + "/textured_simple_reoriented.obj";
      if (std::filesystem::exists(path)) catalogue.push_back(synth::Canonical(name, ReadObj(path)));
      else std::printf("note: %s absent, %s left out\n", path.c_str(), name);
    }
  }

  if (!s.only.empty()) {
    std::erase_if(catalogue, [&](const synth::CatalogueModel& c) { return c.name != s.only; });
    if (catalogue.empty()) {
      std::fprintf(stderr, "--only %s: no such model\n", s.only.c_str());
      return {};
    }
  }
  return catalogue;
}

struct Report {
  MethodTally psorr_tally, orr_tally;
  std::vector<double> decompose_ms, cylinder_share;
};

// Every generated scene through both methods, scored.
Report RunGeneratedScenes(const Settings& s, const std::vector<synth::CatalogueModel>& catalogue,
                          const psorr::ModelLibrary& library, bench::OrrBaseline& baseline,
                          const std::map<std::string, BenchModel>& models) {
  Report r;
  auto& [psorr_tally, orr_tally, decompose_ms, cylinder_share] = r;
  synth::ModelSceneOptions options = s.options;
  options.width = s.width;
  options.height = s.height;
  psorr_tally.name = "PSORR";
  orr_tally.name = "ObjRecRANSAC";
  for (int k = -1; k < s.scenes; ++k) {
    // Scene −1 warms both up (page faults, caches) and is not counted.
    synth::RenderedFrame frame = synth::Render(synth::RandomModelScene(s.seed + static_cast<std::uint64_t>(std::max(k, 0)), catalogue, options));
    const ScenePoints scene = ObjectPoints(frame);
    const PsorrRun p = RunPsorr(scene, library, s.spacing, s.min_segment);
    bench::OrrResult o;
    if (!s.skip_orr && !s.orr_per_segment) o = baseline.Recognize(scene.points, scene.normals);
    if (!s.skip_orr && s.orr_per_segment) {
      const auto start = Clock::now();
      std::vector<int> all(scene.points.size());
      for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
      for (const std::vector<int>& segment : psorr::ConnectedComponents(all, scene.points, 0.015)) {
        if (static_cast<int>(segment.size()) < 4 * s.min_segment) continue;  // raw points: ~4 per thinned cell
        std::vector<Eigen::Vector3d> points, normals;
        for (int i : segment) {
          points.push_back(scene.points[static_cast<std::size_t>(i)]);
          normals.push_back(scene.normals[static_cast<std::size_t>(i)]);
        }
        bench::OrrResult part = baseline.Recognize(points, normals);
        o.hypotheses += part.hypotheses;
        o.verified += part.verified;
        o.verify_seconds += part.verify_seconds;
        const auto best = std::max_element(part.found.begin(), part.found.end(),
                                           [](const auto& a, const auto& b) { return a.confidence < b.confidence; });
        if (best != part.found.end()) o.found.push_back(*best);
      }
      o.total_seconds = Seconds(start, Clock::now());
    }
    if (k < 0) continue;
    Score(p.found, frame.models, models, s.min_points, psorr_tally);
    psorr_tally.ms.push_back(p.seconds * 1000);
    decompose_ms.push_back(p.decompose_seconds * 1000);
    cylinder_share.push_back(p.stats.hypotheses ? static_cast<double>(p.stats.cylinder_hypotheses) / static_cast<double>(p.stats.hypotheses) : 0);
    psorr_tally.hypotheses.push_back(static_cast<double>(p.stats.hypotheses));
    psorr_tally.verified.push_back(static_cast<double>(p.stats.hypotheses));
    psorr_tally.verify_seconds += p.stats.verify_seconds;
    psorr_tally.verified_total += static_cast<double>(p.stats.hypotheses);
    if (!s.skip_orr) {
      std::vector<Detection> found;
      for (const auto& d : o.found) found.push_back({d.model, d.pose});
      Score(found, frame.models, models, s.min_points, orr_tally);
      orr_tally.ms.push_back(o.total_seconds * 1000);
      orr_tally.hypotheses.push_back(static_cast<double>(o.hypotheses));
      orr_tally.verified.push_back(static_cast<double>(o.verified));
      orr_tally.verify_seconds += o.verify_seconds;
      orr_tally.verified_total += static_cast<double>(o.verified);
    }
  }
  return r;
}

void PrintReport(const Settings& s, Report& r) {
  auto& [psorr_tally, orr_tally, decompose_ms, cylinder_share] = r;
  std::printf("\n%d scenes %dx%d, seeds %llu-%llu; instances with >= %d visible points count; occluded: < 90 %% of the silhouette visible\n\n",
              s.scenes, s.width, s.height, static_cast<unsigned long long>(s.seed), static_cast<unsigned long long>(s.seed) + s.scenes - 1, s.min_points);
  std::printf("| method        | recognised (1 cm, 10°) | within 2 cm, 15° | occluded ones | false/scene | hypotheses p50 | verified p50 | µs/verified | ms p50 | ms p90 | err mm / ° p50 |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::printf("%s\n", Row(psorr_tally, s.scenes).c_str());
  if (!s.skip_orr) {
    std::printf("%s\n", Row(orr_tally, s.scenes).c_str());
    const double hyp_ratio = Percentile(orr_tally.hypotheses, 0.5) / std::max(1.0, Percentile(psorr_tally.hypotheses, 0.5));
    const double speed_ratio = Percentile(orr_tally.ms, 0.5) / std::max(1e-9, Percentile(psorr_tally.ms, 0.5));
    const double verify_ratio = (orr_tally.verify_seconds / std::max(1.0, orr_tally.verified_total)) /
                                std::max(1e-12, psorr_tally.verify_seconds / std::max(1.0, psorr_tally.verified_total));
    std::printf("\nratios ObjRecRANSAC / PSORR: hypotheses %.1fx, time per scene %.1fx, verification per hypothesis %.1fx\n",
                hyp_ratio, speed_ratio, verify_ratio);
  }
  std::printf("\nper model (recognised / instances):");
  for (const auto& [name, counts] : psorr_tally.per_model) {
    std::printf(" %s PSORR %d/%d", name.c_str(), counts.first, counts.second);
    if (!s.skip_orr) std::printf(" ORR %d/%d", orr_tally.per_model[name].first, orr_tally.per_model[name].second);
    std::printf(";");
  }
  std::printf("\n");
  std::printf("\nPSORR: decomposition %.1f ms p50 of its %.1f ms per scene; %.0f %% of its hypotheses from cylinders (p50)\n",
              Percentile(decompose_ms, 0.5), Percentile(psorr_tally.ms, 0.5), 100 * Percentile(cylinder_share, 0.5));
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("PSORR and PCL's ObjRecRANSAC on the same generated scenes");
  Settings s;
  AddOptions(app, s);
  CLI11_PARSE(app, argc, argv);
  if (!s.real_scene.empty()) return RunRealScene(s);

  const std::vector<synth::CatalogueModel> catalogue = Catalogue(s);
  if (catalogue.empty()) return 2;
  psorr::ModelLibrary library(s.recognition);
  bench::OrrBaseline baseline(s.orr);
  std::map<std::string, BenchModel> models;
  for (const auto& c : catalogue) {
    BenchModel m;
    m.name = c.name;
    m.points = psorr::SampleMesh(*c.mesh, s.model_spacing);
    m.symmetries = Symmetries(*c.mesh);
    library.Add(c.name, m.points.points, m.points.normals);
    if (!s.skip_orr && !baseline.AddModel(c.name, m.points.points, m.points.normals)) {
      std::fprintf(stderr, "ObjRecRANSAC refused model %s\n", c.name.c_str());
      return 1;
    }
    const auto& g = library.models().back().graph;
    int planes = 0;
    for (const auto& p : g.primitives) planes += p.kind == psorr::PrimitiveKind::kPlane;
    std::printf("model %-16s %5zu points, %2zu primitives (%d planes), %3zu symmetries\n", c.name.c_str(), m.points.points.size(),
                g.primitives.size(), planes, m.symmetries.size());
    models[c.name] = std::move(m);
  }
  std::printf("PSORR library: %zu pairs; ObjRecRANSAC: pair width %.0f mm, voxel %.1f mm, visibility %.2f, object size %.2f\n",
              library.pair_count(), s.orr.pair_width * 1000, s.orr.voxel_size * 1000, s.orr.visibility, s.orr.relative_object_size);

  Report report = RunGeneratedScenes(s, catalogue, library, baseline, models);
  PrintReport(s, report);
  return 0;
}
