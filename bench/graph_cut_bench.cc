// Speed and accuracy of GraphCutColorSegmentation on generated scenes:
// per-frame time on each hypothesis' points and on the whole frame, per-point
// colour accuracy against the ground-truth colours, how many touching or
// stacked pairs of different colours come apart, and how many single objects
// (plain or with a printed band) stay whole.
//
//   build/bin/percas_bench_graph_cut --scenes 40          # the figures in docs/benchmarks.md
//   build/bin/percas_bench_graph_cut --scenes 2 --width 320 --height 240   # CI smoke run
//
// Prints figures only; targets are compared in docs/benchmarks.md.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>

#include "percas/frame_memory.h"
#include "percas/testing/annotator_runner.h"
#include "percas/typesystem/color_labels.h"
#include "percas/typesystem/color_segmentation.h"
#include "percentile.h"
#include "percas/synth/scene_generator.h"

namespace {

using namespace percas;
using percas::bench::Percentile;

struct Figures {
  std::vector<double> roi_ms, frame_ms, fast_ms, hypotheses;
  std::int64_t roi_points = 0, roi_right = 0, frame_points = 0, frame_right = 0, fast_points = 0, fast_right = 0;
  int pairs = 0, pairs_split_before = 0, pairs_split_after = 0;
  int objects = 0, objects_whole = 0, objects_whole_before = 0, banded = 0, banded_whole = 0;
};

double Ms(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - since).count();
}

void CountColours(const Cas& cas, const synth::RenderedFrame& frame, std::int64_t& points, std::int64_t& right) {
  const auto legend = cas.Select<ColorSegmentation>();
  const auto* view = cas.cloud()->FindAttribute(kColorLabelAttribute);
  if (legend.empty() || !view) return;
  const auto* labels = reinterpret_cast<const std::uint16_t*>(frame.labels.data());
  for (std::size_t i = 0; i < view->size(); ++i) {
    const float l = (*view)[i];
    if (!std::isfinite(l) || labels[i] < synth::kFirstObjectLabel) continue;
    const std::size_t k = labels[i] - synth::kFirstObjectLabel;
    if (k >= frame.objects.size()) continue;
    const auto& spec = frame.objects[k].spec;
    if (spec.band_color) continue;  // its truth is not one colour per object
    ++points;
    right += legend.front()->labels[static_cast<std::size_t>(l)] == EnumName(spec.color);
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("Speed and accuracy of GraphCutColorSegmentation on generated scenes");
  int scenes = 40, width = 640, height = 480;
  std::uint64_t seed = 20000;
  double printed = 0.5;
  bool frame_mode = true;
  app.add_option("--scenes", scenes, "generated clutter scenes (touching and stacked pairs)")->check(CLI::Range(1, 100000));
  app.add_option("--seed", seed, "first scene's seed");
  app.add_option("--width", width)->check(CLI::Range(64, 4096));
  app.add_option("--height", height)->check(CLI::Range(48, 4096));
  app.add_option("--printed", printed, "share of pairs with a printed band on one object")->check(CLI::Range(0.0, 1.0));
  app.add_option("--whole-frame", frame_mode, "also label every valid point of each frame (slow)");
  CLI11_PARSE(app, argc, argv);
  RetainFreedFrameMemory();  // as the CLI does: freed buffers are not faulted in again on every frame

  testing::AnnotatorRunner normals("NormalEstimator");
  testing::AnnotatorRunner planes("PlaneAnnotator", "{min_inliers: 2000}");
  testing::AnnotatorRunner clusters("ClusterExtractor");
  testing::AnnotatorRunner roi("GraphCutColorSegmentation", "{split: true}");
  testing::AnnotatorRunner whole("GraphCutColorSegmentation", "{region: frame}");
  testing::AnnotatorRunner whole_fast("GraphCutColorSegmentation", "{region: frame, candidate_labels: 3}");
  synth::ClutterSceneOptions options;
  options.width = width;
  options.height = height;
  options.printed_share = printed;
  Figures f;
  constexpr int kWarmUp = 2;  // the first frames pay page faults
  for (int s = -kWarmUp; s < scenes; ++s) {
    const auto frame = synth::Render(synth::RandomClutterScene(seed + static_cast<std::uint64_t>(s + kWarmUp), options));
    Cas cas;
    cas.cloud() = frame.cloud;
    cas.camera_to_world() = frame.spec.camera_to_world;
    for (auto* step : {&normals, &planes, &clusters}) {
      if (!step->Process(cas).ok()) return 1;
    }
    const std::vector<double> before = synth::BestHypothesisIou(cas, frame);
    std::vector<bool> split_before;
    for (const auto& truth : frame.objects) split_before.push_back(synth::HypothesesMostlyOn(cas, frame, truth.label, 300) >= 2);
    Cas frame_cas;
    frame_cas.cloud() = cas.cloud();
    auto start = std::chrono::steady_clock::now();
    if (!roi.Process(cas).ok()) return 1;
    const double roi_ms = Ms(start);
    start = std::chrono::steady_clock::now();
    if (frame_mode && !whole.Process(frame_cas).ok()) return 1;
    const double frame_ms = Ms(start);
    Cas fast_cas;
    fast_cas.cloud() = cas.cloud();
    start = std::chrono::steady_clock::now();
    if (frame_mode && !whole_fast.Process(fast_cas).ok()) return 1;
    const double fast_ms = Ms(start);
    if (s < 0) continue;
    f.roi_ms.push_back(roi_ms);
    f.frame_ms.push_back(frame_ms);
    f.fast_ms.push_back(fast_ms);
    f.hypotheses.push_back(static_cast<double>(cas.hypotheses().size()));
    CountColours(cas, frame, f.roi_points, f.roi_right);
    CountColours(frame_cas, frame, f.frame_points, f.frame_right);
    CountColours(fast_cas, frame, f.fast_points, f.fast_right);
    const std::vector<double> after = synth::BestHypothesisIou(cas, frame);
    for (std::size_t k = 0; k + 1 < frame.objects.size(); k += 2) {  // objects come in pairs
      if (frame.objects[k].visible_points < 300 || frame.objects[k + 1].visible_points < 300) continue;
      ++f.pairs;
      f.pairs_split_before += before[k] >= 0.5 && before[k + 1] >= 0.5;
      f.pairs_split_after += after[k] >= 0.5 && after[k + 1] >= 0.5;
    }
    for (std::size_t k = 0; k < frame.objects.size(); ++k) {
      const auto& truth = frame.objects[k];
      if (truth.visible_points < 300) continue;
      const bool whole_object = synth::HypothesesMostlyOn(cas, frame, truth.label, 300) < 2;
      ++f.objects;
      f.objects_whole += whole_object;
      f.objects_whole_before += !split_before[k];
      if (truth.spec.band_color) {
        ++f.banded;
        f.banded_whole += whole_object;
      }
    }
  }
  auto ratio = [](auto a, auto b) { return b ? static_cast<double>(a) / static_cast<double>(b) : 0.0; };
  std::printf("GraphCutColorSegmentation on %d generated clutter scenes (%dx%d, seeds %llu-, %.0f %% of pairs printed), "
              "after %d warm-up frames\n\n",
              scenes, width, height, static_cast<unsigned long long>(seed + kWarmUp), printed * 100, kWarmUp);
  std::printf("  time, hypotheses' points (%.1f per frame)   median %.1f ms, p95 %.1f ms\n", Percentile(f.hypotheses, 0.5),
              Percentile(f.roi_ms, 0.5), Percentile(f.roi_ms, 0.95));
  std::printf("  time, whole frame (11 labels)              median %.1f ms, p95 %.1f ms\n", Percentile(f.frame_ms, 0.5),
              Percentile(f.frame_ms, 0.95));
  std::printf("  time, whole frame, 3 labels per point      median %.1f ms, p95 %.1f ms\n",
              Percentile(f.fast_ms, 0.5), Percentile(f.fast_ms, 0.95));
  std::printf("  per-point colour accuracy, hypotheses      %.3f (%lld points)\n", ratio(f.roi_right, f.roi_points),
              static_cast<long long>(f.roi_points));
  std::printf("  per-point colour accuracy, whole frame     %.3f (%lld object points)\n",
              ratio(f.frame_right, f.frame_points), static_cast<long long>(f.frame_points));
  std::printf("  per-point colour accuracy, frame, 3 labels  %.3f\n", ratio(f.fast_right, f.fast_points));
  std::printf("  pairs split into both objects              %d / %d = %.3f (geometry alone: %.3f)\n", f.pairs_split_after,
              f.pairs, ratio(f.pairs_split_after, f.pairs), ratio(f.pairs_split_before, f.pairs));
  std::printf("  objects not split in two                   %d / %d = %.3f (geometry alone: %.3f)\n", f.objects_whole,
              f.objects, ratio(f.objects_whole, f.objects), ratio(f.objects_whole_before, f.objects));
  std::printf("  objects with a printed band kept whole     %d / %d = %.3f\n", f.banded_whole, f.banded,
              ratio(f.banded_whole, f.banded));
  return 0;
}
