// Identity resolution over generated sequences: an orbiting camera while
// objects are added, moved and taken away (ground-truth identities), through
// the shipped tabletop pipeline. Reports true objects per object hypothesis,
// identity purity, wrongly merged objects and the resolution step's time;
// then the resolution alone with 20 remembered objects.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdlib>
#include <chrono>
#include <cstdio>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "identity_resolution/identity_resolver.h"
#include "percas/engine.h"
#include "percas/frame_memory.h"
#include "percas/pipeline/pipeline_loader.h"
#include "percas/registry.h"
#include "percas/typesystem/object_identity.h"
#include "percentile.h"
#include "percas/synth/scene_generator.h"

using namespace percas;
namespace identity = percas::annotators::identity;

namespace {

using percas::bench::Percentile;

// 20 remembered objects and 11 observations, as a busy table gives them.
double ResolutionMicroseconds(int beliefs_count, int observation_count) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> place(-0.6, 0.6), size(0.05, 0.25), bin(0, 1);
  const auto random_observation = [&] {
    identity::Observation o;
    o.position = Eigen::Vector3d(place(rng), place(rng), 0.8);
    o.extent = Eigen::Vector3d(size(rng), size(rng), size(rng));
    o.color_histogram.resize(192);
    for (auto& x : o.color_histogram) x = static_cast<float>(bin(rng));
    o.shape = static_cast<ShapeName>(rng() % 4);
    o.shape_confidence = 0.8f;
    return o;
  };
  std::vector<ObjectBelief> beliefs(static_cast<std::size_t>(beliefs_count));
  for (auto& b : beliefs) identity::Observe(b, random_observation(), 1, 0, "f");
  std::vector<identity::Observation> observations;
  for (int i = 0; i < observation_count; ++i) {
    auto o = beliefs[static_cast<std::size_t>(i)].position;  // most are remembered objects, slightly moved
    auto obs = random_observation();
    obs.position = o + Eigen::Vector3d(0.01, -0.01, 0);
    obs.color_histogram = beliefs[static_cast<std::size_t>(i)].color_histogram;
    obs.extent = beliefs[static_cast<std::size_t>(i)].extent;
    observations.push_back(obs);
  }
  const std::vector<bool> empty(beliefs.size(), false);
  const int repeats = 2000;
  std::size_t matched = 0;
  const auto start = std::chrono::steady_clock::now();
  for (int r = 0; r < repeats; ++r) {
    const auto resolution = identity::Resolve(observations, beliefs, empty, identity::ResolverParams{});
    matched += static_cast<std::size_t>(std::count_if(resolution.belief_of.begin(), resolution.belief_of.end(),
                                                      [](int j) { return j >= 0; }));
  }
  const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count() / repeats;
  if (matched == 0) std::fprintf(stderr, "warning: nothing matched in the micro-benchmark\n");
  return us;
}

}  // namespace

int main(int argc, char** argv) {
  RetainFreedFrameMemory();
  CLI::App app{"Identity resolution over generated sequences"};
  int sequences = 3, frames = 60, initial = 6, max_objects = 11, event_every = 6, width = 640, height = 480;
  std::uint64_t seed = 500;
  std::string pipeline = std::string(PERCAS_SOURCE_DIR) + "/pipelines/tabletop.yaml";
  app.add_option("--sequences", sequences)->check(CLI::Range(1, 1000));
  app.add_option("--frames", frames, "frames per sequence")->check(CLI::Range(2, 100000));
  app.add_option("--initial-objects", initial)->check(CLI::Range(1, 30));
  app.add_option("--max-objects", max_objects, "distinct objects per sequence")->check(CLI::Range(1, 30));
  app.add_option("--event-every", event_every, "frames between changes")->check(CLI::Range(0, 100000));
  app.add_option("--seed", seed);
  app.add_option("--width", width)->check(CLI::Range(64, 4096));
  app.add_option("--height", height)->check(CLI::Range(48, 4096));
  app.add_option("--pipeline", pipeline);
  CLI11_PARSE(app, argc, argv);
  try {
    Registry registry;
    registry.LoadDefaultPlugins();
    const double area = static_cast<double>(width) * height / (640.0 * 480.0);
    const std::vector<std::string> overrides = {
        "planes.min_inliers=" + std::to_string(std::max(200, static_cast<int>(2000 * area))),
        "clusters.min_points=" + std::to_string(std::max(30, static_cast<int>(100 * area))),
        "flat_objects.min_points=" + std::to_string(std::max(30, static_cast<int>(100 * area)))};
    const PipelineConfig config = LoadPipeline(pipeline, registry, overrides);
    int true_objects = 0, hypotheses = 0, wrong_merges = 0, split_objects = 0;
    std::int64_t detections = 0, majority = 0;
    std::vector<double> step_ms;
    std::size_t most_remembered = 0;
    for (int s = 0; s < sequences; ++s) {
      synth::SequenceOptions options;
      options.width = width;
      options.height = height;
      options.frames = frames;
      options.initial_objects = initial;
      options.max_objects = max_objects;
      options.event_every = event_every;
      const synth::Sequence sequence = synth::RandomSequence(seed + static_cast<std::uint64_t>(s), options);
      Engine engine(config, registry);  // a fresh belief state per sequence
      std::map<std::string, std::map<std::string, int>> truths_of;  // identity -> truth -> detections
      std::set<std::string> truths;
      if (std::getenv("PERCAS_BENCH_TRACE")) {
        for (const auto& e : sequence.events) std::fprintf(stderr, "event f%d %s %s\n", e.frame, e.kind.c_str(), e.object.c_str());
      }
      for (std::size_t f = 0; f < sequence.frames.size(); ++f) {
        synth::RenderedFrame frame = synth::Render(sequence.frames[f]);
        Cas cas;
        cas.cloud() = std::move(frame.cloud);
        cas.camera_to_world() = frame.spec.camera_to_world;
        cas.set_frame_index(f);
        cas.set_stamp_ns(1765700000000000000LL + static_cast<std::int64_t>(f) * 100000000LL);
        const FrameResult result = engine.Process(cas);
        for (const auto& fail : result.failures) std::fprintf(stderr, "%s\n", fail.message.c_str());
        if (f >= 2) {  // the first frames pay page faults
          for (const auto& t : result.timings) {
            if (t.step == "identity") step_ms.push_back(t.ms);
          }
        }
        for (const auto& h : cas.hypotheses()) {
          const auto* id = h.Find<ObjectIdentity>();
          if (!id) continue;
          const auto label = synth::MajorityLabelOf(frame.labels, h.indices());
          // Hypotheses of the table, the floor or nothing are not objects.
          if (label.label < synth::kFirstObjectLabel || 2 * label.count < static_cast<std::int64_t>(h.indices().size())) continue;
          const std::string truth = frame.spec.objects.at(label.label - synth::kFirstObjectLabel).id;
          ++truths_of[id->object_id][truth];
          if (std::getenv("PERCAS_BENCH_TRACE")) {
            std::fprintf(stderr, "f%zu %s -> %s (p %.2f, %zu points)\n", f, truth.c_str(), id->object_id.c_str(),
                         static_cast<double>(h.annotations().back().confidence), h.indices().size());
          }
          truths.insert(truth);
        }
      }
      std::map<std::string, int> identities_per_truth;
      for (const auto& [id, counts] : truths_of) {
        ++hypotheses;
        int best = 0, total = 0, second_objects = 0;
        std::string best_truth;
        for (const auto& [truth, n] : counts) {
          total += n;
          if (n > best) best = n, best_truth = truth;
        }
        for (const auto& [truth, n] : counts) second_objects += truth != best_truth && n >= 2;
        detections += total;
        majority += best;
        wrong_merges += second_objects > 0;
        ++identities_per_truth[best_truth];
      }
      for (const auto& [truth, n] : identities_per_truth) split_objects += n > 1;
      true_objects += static_cast<int>(truths.size());
      most_remembered = std::max(most_remembered, truths_of.size());
      std::printf("sequence %d (seed %llu): %zu true objects seen, %zu identities\n", s,
                  static_cast<unsigned long long>(seed + static_cast<std::uint64_t>(s)), truths.size(), truths_of.size());
    }
    std::printf("\nidentity resolution on %d sequences x %d frames (%dx%d, up to %d objects, a change every %d frames):\n",
                sequences, frames, width, height, max_objects, event_every);
    std::printf("  true objects / object hypotheses     %d / %d = %.3f (target >= 0.9; PERCAP 0.57)\n", true_objects,
                hypotheses, hypotheses ? static_cast<double>(true_objects) / hypotheses : 0.0);
    std::printf("  identity purity                      %.3f (target >= 0.95)\n",
                detections ? static_cast<double>(majority) / static_cast<double>(detections) : 0.0);
    std::printf("  identities wrongly merging objects   %d (target 0)\n", wrong_merges);
    std::printf("  objects split over identities        %d\n", split_objects);
    std::printf("  resolution step, ms per frame        %.3f median / %.3f p95 (up to %zu remembered)\n",
                Percentile(step_ms, 0.5), Percentile(step_ms, 0.95), most_remembered);
    std::printf("  assignment alone, 20 remembered and 11 seen: %.1f us (target <= 3 ms)\n",
                ResolutionMicroseconds(20, 11));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "percas_bench_identity: %s\n", e.what());
    return 1;
  }
  return 0;
}
