// Accuracy and speed of pipelines/tabletop.yaml on generated scenes (with
// ground truth) and, when present, on the labelled real mOSD scenes.
//
//   build/bin/percas_bench_tabletop --scenes 100            # the full figures
//   build/bin/percas_bench_tabletop --scenes 3 --width 320 --height 240   # CI smoke run
//
// Scenes use seeds 10000+ (tests use seeds below 1000). Prints figures only;
// the targets are compared in docs/benchmarks.md, not asserted here.
#include <CLI/CLI.hpp>

#include "percas/frame_memory.h"
#include <algorithm>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <map>
#include <numeric>

#include "percas/engine.h"
#include "percas/error.h"
#include "percas/io/pcd_io.h"
#include "percas/pipeline/pipeline_loader.h"
#include "percas/typesystem/color_labels.h"
#include "percas/typesystem/oriented_box.h"
#include "percas/typesystem/shape_label.h"
#include "percas/typesystem/size_label.h"
#include "percentile.h"
#include "percas/synth/scene_generator.h"

namespace {

using percas::bench::Percentile;

using namespace percas;

struct Accuracy {
  int truth = 0, truth_found = 0;            // objects with enough visible points
  int truth_3d = 0, truth_3d_found = 0;      // the same, without flat objects
  int hypotheses = 0, hypotheses_true = 0;
  int color_right = 0, size_right = 0, shape_right = 0, shape_known = 0;
  std::vector<double> centroid_errors;
};

// Each hypothesis is assigned to the truth object most of its points show;
// it matches when their intersection over union is at least 0.5.
void ScoreFrame(const synth::RenderedFrame& frame, const Cas& cas, int min_visible, Accuracy& a) {
  const auto* labels = reinterpret_cast<const std::uint16_t*>(frame.labels.data());
  std::map<std::uint16_t, std::int64_t> truth_points;
  for (std::size_t i = 0; i < frame.cloud.size(); ++i) {
    if (PointCloud::IsValid(frame.cloud.positions()[i])) ++truth_points[labels[i]];
  }
  std::map<std::uint16_t, const Hypothesis*> found;
  for (const auto& h : cas.hypotheses()) {
    ++a.hypotheses;
    const auto shown = synth::MajorityLabelOf(frame.labels, h.indices());
    if (shown.label < synth::kFirstObjectLabel) continue;
    const double iou = static_cast<double>(shown.count) /
                       static_cast<double>(truth_points[shown.label] + static_cast<std::int64_t>(h.indices().size()) -
                                           shown.count);
    if (iou < 0.5) continue;
    ++a.hypotheses_true;
    found[shown.label] = &h;
  }
  for (const auto& truth : frame.objects) {
    if (truth.visible_points < min_visible) continue;
    const bool flat = truth.spec.shape == ShapeName::kFlat;
    ++a.truth;
    a.truth_3d += !flat;
    auto it = found.find(truth.label);
    if (it == found.end()) continue;
    ++a.truth_found;
    a.truth_3d_found += !flat;
    const Hypothesis& h = *it->second;
    if (const auto* c = h.Find<ColorLabels>()) a.color_right += c->colors.front() == truth.spec.color;
    if (const auto* s = h.Find<SizeLabel>()) a.size_right += s->size == truth.size;
    if (const auto* s = h.Find<ShapeLabel>()) {
      ++a.shape_known;
      a.shape_right += s->shape == truth.spec.shape;
    }
    if (const auto* b = h.Find<OrientedBox>()) {
      a.centroid_errors.push_back((b->centroid.cast<double>() - truth.visible_centroid_camera).norm());
    }
  }
}

// Touching and stacked pairs (RandomClutterScene): how many objects come
// out as their own hypothesis (IoU >= 0.5), and the mean best IoU.
void ScoreClutter(int scenes, std::uint64_t seed, int width, int height, int min_visible, Engine& engine) {
  synth::ClutterSceneOptions options;
  options.width = width;
  options.height = height;
  int objects = 0, own = 0, pairs = 0, pairs_split = 0;
  double iou_sum = 0;
  for (int s = 0; s < scenes; ++s) {
    synth::RenderedFrame frame = synth::Render(synth::RandomClutterScene(seed + static_cast<std::uint64_t>(s), options));
    Cas cas;
    cas.cloud() = frame.cloud;
    cas.camera_to_world() = frame.spec.camera_to_world;
    engine.Process(cas);
    const std::vector<double> best_iou = synth::BestHypothesisIou(cas, frame);
    std::vector<bool> own_of(frame.objects.size(), false), counted(frame.objects.size(), false);
    for (std::size_t k = 0; k < frame.objects.size(); ++k) {
      if (frame.objects[k].visible_points < min_visible) continue;
      counted[k] = true;
      const double best = best_iou[k];
      ++objects;
      iou_sum += best;
      own_of[k] = best >= 0.5;
      own += own_of[k];
    }
    for (std::size_t k = 0; k + 1 < frame.objects.size(); k += 2) {  // objects come in pairs
      if (!counted[k] || !counted[k + 1]) continue;
      ++pairs;
      pairs_split += own_of[k] && own_of[k + 1];
    }
  }
  std::printf("\ntouching and stacked pairs (%d generated scenes, %dx%d, seeds %llu-):\n", scenes, width, height,
              static_cast<unsigned long long>(seed));
  std::printf("  objects as their own hypothesis      %d / %d = %.3f\n", own, objects, objects ? static_cast<double>(own) / objects : 0.0);
  std::printf("  pairs split into both objects        %d / %d = %.3f\n", pairs_split, pairs,
              pairs ? static_cast<double>(pairs_split) / pairs : 0.0);
  std::printf("  mean best mask IoU                   %.3f\n", objects ? iou_sum / objects : 0.0);
}

void ScoreMosd(const std::string& dir, Engine& engine) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) {
    std::printf("\nmOSD: %s not present, skipped\n", dir.c_str());
    return;
  }
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().extension() == ".pcd") files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  int parts = 0, parts_found = 0, objects = 0, objects_found = 0;
  std::int64_t object_points = 0, covered = 0, hypothesis_points = 0, hypothesis_on_objects = 0;
  for (const auto& file : files) {
    Cas cas;
    cas.set_source(file);
    cas.cloud() = ReadPcd(file);
    const auto labels = cas.cloud()->labels();  // the ground truth, kept aside
    engine.Process(cas);
    // Parts: label 10·k + j; objects: label / 10 (README of the dataset).
    std::map<std::uint32_t, std::int64_t> part_size, object_size;
    for (std::size_t i = 0; i < labels.size(); ++i) {
      if (labels[i] < 10 || !PointCloud::IsValid(cas.cloud()->positions()[i])) continue;
      ++part_size[labels[i]];
      ++object_size[labels[i] / 10];
      ++object_points;
    }
    std::vector<char> in_hypothesis(labels.size(), 0);
    auto best_iou = [&](auto key_of, std::uint32_t key, std::int64_t size) {
      double best = 0;
      for (const auto& h : cas.hypotheses()) {
        std::int64_t shared = 0;
        for (int i : h.indices()) shared += labels[i] >= 10 && key_of(labels[i]) == key;
        best = std::max(best, static_cast<double>(shared) /
                                  static_cast<double>(size + static_cast<std::int64_t>(h.indices().size()) - shared));
      }
      return best;
    };
    for (const auto& [part, size] : part_size) {
      ++parts;
      parts_found += best_iou([](std::uint32_t l) { return l; }, part, size) >= 0.5;
    }
    for (const auto& [object, size] : object_size) {
      ++objects;
      objects_found += best_iou([](std::uint32_t l) { return l / 10; }, object, size) >= 0.5;
    }
    for (const auto& h : cas.hypotheses()) {
      for (int i : h.indices()) {
        ++hypothesis_points;
        if (labels[i] >= 10) {
          ++hypothesis_on_objects;
          if (!in_hypothesis[static_cast<std::size_t>(i)]) ++covered;
          in_hypothesis[static_cast<std::size_t>(i)] = 1;
        }
      }
    }
  }
  std::printf("\nmOSD learn scenes (%zu, real, no camera pose):\n", files.size());
  std::printf("  object parts found at IoU >= 0.5   %d / %d = %.3f\n", parts_found, parts,
              parts ? static_cast<double>(parts_found) / parts : 0.0);
  std::printf("  whole objects found at IoU >= 0.5  %d / %d = %.3f\n", objects_found, objects,
              objects ? static_cast<double>(objects_found) / objects : 0.0);
  std::printf("  point precision                    %.3f\n",
              hypothesis_points ? static_cast<double>(hypothesis_on_objects) / static_cast<double>(hypothesis_points) : 0.0);
  std::printf("  point recall                       %.3f\n",
              object_points ? static_cast<double>(covered) / static_cast<double>(object_points) : 0.0);
}

}  // namespace

int main(int argc, char** argv) {
  percas::RetainFreedFrameMemory();  // as the CLI does
  CLI::App app{"Accuracy and speed of the tabletop pipeline"};
  int scenes = 100;
  std::uint64_t seed = 10000;
  int width = 640, height = 480;
  std::string pipeline = std::string(PERCAS_SOURCE_DIR) + "/pipelines/tabletop.yaml";
  const char* shared = std::getenv("PERCAS_SHARED_DATA");
  std::string mosd = (shared ? std::string(shared) : std::string(PERCAS_SOURCE_DIR) + "/../shared/data") +
                     "/real/mosd-learn";
  app.add_option("--scenes", scenes, "generated scenes")->check(CLI::Range(1, 100000));
  app.add_option("--seed", seed, "first scene's seed");
  app.add_option("--width", width)->check(CLI::Range(64, 4096));
  app.add_option("--height", height)->check(CLI::Range(48, 4096));
  app.add_option("--pipeline", pipeline, "pipeline descriptor");
  app.add_option("--mosd", mosd, "directory of the labelled mOSD scenes");
  int clutter = 0;
  app.add_option("--clutter", clutter, "also score this many generated scenes of touching and stacked pairs")
      ->check(CLI::Range(0, 100000));
  CLI11_PARSE(app, argc, argv);

  try {
    Registry registry;
    registry.LoadDefaultPlugins();
    // Segment sizes scale with the image area.
    const double area = static_cast<double>(width) * height / (640.0 * 480.0);
    const std::string min_inliers = std::to_string(std::max(200, static_cast<int>(2000 * area)));
    const std::string min_points = std::to_string(std::max(30, static_cast<int>(100 * area)));
    // Only for the steps this pipeline has (--pipeline may name a shorter chain).
    std::vector<std::string> overrides;
    for (const auto& step : LoadPipeline(pipeline, registry).steps) {
      if (step.name == "planes") overrides.push_back("planes.min_inliers=" + min_inliers);
      if (step.name == "clusters") overrides.push_back("clusters.min_points=" + min_points);
      if (step.name == "flat_objects") overrides.push_back("flat_objects.min_points=" + min_points);
    }
    Engine engine(LoadPipeline(pipeline, registry, overrides), registry);
    synth::GeneratorOptions options;
    options.width = width;
    options.height = height;
    const int min_visible = std::max(20, static_cast<int>(400 * area));

    // Warm-up: the first frames of a run pay page faults.
    for (int w = 0; w < 2; ++w) {
      synth::RenderedFrame frame = synth::Render(synth::RandomScene(seed + 99999 + static_cast<std::uint64_t>(w), options));
      Cas cas;
      cas.cloud() = std::move(frame.cloud);
      cas.camera_to_world() = frame.spec.camera_to_world;
      engine.Process(cas);
    }

    Accuracy accuracy;
    std::vector<double> totals;
    std::map<std::string, std::vector<double>> steps;
    for (int s = 0; s < scenes; ++s) {
      synth::RenderedFrame frame = synth::Render(synth::RandomScene(seed + static_cast<std::uint64_t>(s), options));
      Cas cas;
      cas.set_frame_index(static_cast<std::uint64_t>(s));
      cas.cloud() = frame.cloud;  // the frame keeps its copy for scoring
      cas.camera_to_world() = frame.spec.camera_to_world;
      const FrameResult result = engine.Process(cas);
      for (const auto& f : result.failures) std::fprintf(stderr, "%s\n", f.message.c_str());
      totals.push_back(result.total_ms);
      for (const auto& t : result.timings) steps[t.step].push_back(t.ms);
      ScoreFrame(frame, cas, min_visible, accuracy);
    }

    auto ratio = [](int a, int b) { return b ? static_cast<double>(a) / b : 0.0; };
    std::printf("tabletop pipeline on %d generated scenes (%dx%d, seeds %llu-%llu):\n", scenes, width, height,
                static_cast<unsigned long long>(seed), static_cast<unsigned long long>(seed + scenes - 1));
    std::printf("  recall, objects >= %d visible points  %d / %d = %.3f\n", min_visible, accuracy.truth_found,
                accuracy.truth, ratio(accuracy.truth_found, accuracy.truth));
    std::printf("  recall, without flat objects         %d / %d = %.3f\n", accuracy.truth_3d_found,
                accuracy.truth_3d, ratio(accuracy.truth_3d_found, accuracy.truth_3d));
    std::printf("  precision                            %d / %d = %.3f\n", accuracy.hypotheses_true,
                accuracy.hypotheses, ratio(accuracy.hypotheses_true, accuracy.hypotheses));
    std::printf("  colour accuracy (found objects)      %.3f\n", ratio(accuracy.color_right, accuracy.truth_found));
    std::printf("  size accuracy (found objects)        %.3f\n", ratio(accuracy.size_right, accuracy.truth_found));
    if (accuracy.shape_known > 0) {
      std::printf("  shape accuracy                       %.3f\n", ratio(accuracy.shape_right, accuracy.shape_known));
    } else {
      std::printf("  shape accuracy                       n/a (no shape annotator in the pipeline)\n");
    }
    std::printf("  centroid error median / p95          %.1f / %.1f mm\n",
                1000 * Percentile(accuracy.centroid_errors, 0.5), 1000 * Percentile(accuracy.centroid_errors, 0.95));
    std::printf("\nspeed per frame (after 2 warm-up frames), ms: median / p95\n");
    std::printf("  %-16s %8.1f / %.1f\n", "total", Percentile(totals, 0.5), Percentile(totals, 0.95));
    for (const auto& [step, times] : steps) {
      std::printf("  %-16s %8.1f / %.1f\n", step.c_str(), Percentile(times, 0.5), Percentile(times, 0.95));
    }

    if (clutter > 0) ScoreClutter(clutter, seed, width, height, min_visible, engine);

    Engine real_engine(LoadPipeline(pipeline, registry), registry);
    ScoreMosd(mosd, real_engine);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "percas_bench_tabletop: %s\n", e.what());
    return 1;
  }
  return 0;
}
