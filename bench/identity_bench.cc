// Identity resolution over generated sequences: an orbiting camera while
// objects are added, moved (also while their place is out of view), taken
// away and put back (ground-truth identities), through the shipped tabletop
// pipeline, under three pose conditions: exact camera poses, poses with a
// robot localisation's noise, and no poses. Reports true objects per object
// identity, identity purity, wrongly merged objects, identity warnings and
// the resolution step's time; then the resolution alone with 20 remembered
// objects.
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

#include "identity_resolution/identity_tracker.h"
#include "percas/engine.h"
#include "percas/frame_memory.h"
#include "percas/pipeline/pipeline_loader.h"
#include "percas/registry.h"
#include "percas/typesystem/identity_aliases.h"
#include "percas/typesystem/object_identity.h"
#include "percas/typesystem/oriented_box.h"
#include "percentile.h"
#include "percas/synth/scene_generator.h"

using namespace percas;
namespace identity = percas::annotators::identity;

namespace {

using percas::bench::Percentile;

// 20 remembered objects and 11 observations, as a busy table gives them,
// through the whole tracker: without a camera pose, so the camera motion
// estimate is included.
double ResolutionMicroseconds(int beliefs_count, int observation_count) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> place(-0.6, 0.6), size(0.05, 0.25), bin(0, 1);
  const auto random_observation = [&] {
    identity::Observation o;
    o.position = Eigen::Vector3d(place(rng), place(rng), 1.2);
    o.extent = Eigen::Vector3d(size(rng), size(rng), size(rng));
    o.color_histogram.resize(192);
    for (auto& x : o.color_histogram) x = static_cast<float>(bin(rng));
    o.shape = static_cast<ShapeName>(rng() % 4);
    o.shape_confidence = 0.8f;
    return o;
  };
  identity::IdentityTracker tracker(identity::ResolverParams{});
  identity::TrackerFrame first;
  for (int i = 0; i < beliefs_count; ++i) first.observations.push_back(random_observation());
  tracker.Track(first);
  identity::TrackerFrame frame;
  frame.observations.assign(first.observations.begin(), first.observations.begin() + observation_count);
  // The camera turned a little: every object seen 2 cm and 1 degree off.
  const Eigen::Isometry3d motion = Eigen::Translation3d(0.02, 0, 0) * Eigen::AngleAxisd(0.017, Eigen::Vector3d::UnitZ());
  for (auto& o : frame.observations) o.position = motion * o.position;
  const int repeats = 2000;
  std::size_t matched = 0;
  const auto start = std::chrono::steady_clock::now();
  for (int r = 0; r < repeats; ++r) {
    const auto result = tracker.Track(frame);
    matched += static_cast<std::size_t>(std::count_if(result.observations.begin(), result.observations.end(),
                                                      [](const auto& t) { return !t.is_new; }));
  }
  const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count() / repeats;
  if (matched == 0) std::fprintf(stderr, "warning: nothing matched in the micro-benchmark\n");
  return us;
}

struct Condition {
  std::string name;
  double noise_mm = 0, noise_deg = 0;
  bool poses = true;
};

struct Figures {
  int true_objects = 0, identities = 0, wrong_merges = 0, split_objects = 0, warned_frames = 0, frames = 0;
  std::int64_t detections = 0, majority = 0;
  std::vector<double> step_ms;
  std::size_t most_remembered = 0;
};

struct Run {
  const PipelineConfig* config;
  const Registry* registry;
  synth::SequenceOptions options;
  std::uint64_t seed;
  int sequences;
  bool trace;
};

Figures RunCondition(const Run& run, const Condition& condition) {
  Figures out;
  for (int s = 0; s < run.sequences; ++s) {
    synth::SequenceOptions options = run.options;
    options.pose_noise_mm = condition.noise_mm;
    options.pose_noise_deg = condition.noise_deg;
    options.poses = condition.poses;
    const std::uint64_t seed = run.seed + static_cast<std::uint64_t>(s);
    const synth::Sequence sequence = synth::RandomSequence(seed, options);
    Engine engine(*run.config, *run.registry);  // a fresh belief state per sequence
    std::map<std::string, std::map<std::string, int>> truths_of;  // identity -> truth -> detections
    std::set<std::string> truths;
    std::map<std::string, std::string> folded;  // a former identity -> the object's identity (late merges)
    if (run.trace) {
      for (const auto& e : sequence.events) {
        std::fprintf(stderr, "event f%d %s %s%s\n", e.frame, e.kind.c_str(), e.object.c_str(),
                     e.kind == "moved" && !e.place_in_view ? " (place out of view)" : "");
      }
    }
    for (std::size_t f = 0; f < sequence.frames.size(); ++f) {
      synth::RenderedFrame frame = synth::Render(sequence.frames[f]);
      Cas cas;
      cas.cloud() = std::move(frame.cloud);
      if (sequence.reported_poses[f]) cas.camera_to_world() = *sequence.reported_poses[f];
      cas.set_frame_index(f);
      cas.set_stamp_ns(1765700000000000000LL + static_cast<std::int64_t>(f) * 100000000LL);
      const FrameResult result = engine.Process(cas);
      for (const auto& fail : result.failures) std::fprintf(stderr, "%s\n", fail.message.c_str());
      ++out.frames;
      bool warned = false;
      for (const auto& w : cas.warnings()) {
        if (w.step != "identity") continue;
        warned = true;
        if (run.trace) std::fprintf(stderr, "f%zu warning: %s\n", f, w.message.c_str());
      }
      out.warned_frames += warned;
      if (f >= 2) {  // the first frames pay page faults
        for (const auto& t : result.timings) {
          if (t.step == "identity") out.step_ms.push_back(t.ms);
        }
      }
      for (const auto& h : cas.hypotheses()) {
        const auto* id = h.Find<ObjectIdentity>();
        if (!id) continue;
        if (const auto* aliases = h.Find<IdentityAliases>()) {
          for (const auto& former : aliases->object_ids) folded[former] = id->object_id;
        }
        const auto label = synth::MajorityLabelOf(frame.labels, h.indices());
        // Hypotheses of the table, the floor or nothing are not objects.
        if (label.label < synth::kFirstObjectLabel || 2 * label.count < static_cast<std::int64_t>(h.indices().size())) continue;
        const std::string truth = frame.spec.objects.at(label.label - synth::kFirstObjectLabel).id;
        ++truths_of[id->object_id][truth];
        if (run.trace) {
          std::string box;
          if (const auto* b = h.Find<OrientedBox>()) {
            const Eigen::Vector3d at = sequence.frames[f].camera_to_world * b->position.cast<double>();
            char text[160];
            std::snprintf(text, sizeof text, ", box %.3f %.3f %.3f at world %.2f %.2f %.2f", b->extent.x(), b->extent.y(),
                          b->extent.z(), at.x(), at.y(), at.z());
            box = text;
          }
          std::fprintf(stderr, "f%zu %s -> %s (p %.2f, %zu points%s)\n", f, truth.c_str(), id->object_id.c_str(),
                       static_cast<double>(h.annotations().back().confidence), h.indices().size(), box.c_str());
        }
        truths.insert(truth);
      }
    }
    // Scored as the memory holds them at the end: a former identity's
    // views count for the object it was found to be.
    for (const auto& [former, now] : folded) {
      const auto it = truths_of.find(former);
      if (it == truths_of.end()) continue;
      for (const auto& [truth, n] : it->second) truths_of[now][truth] += n;
      truths_of.erase(former);
    }
    std::map<std::string, int> identities_per_truth;
    for (const auto& [id, counts] : truths_of) {
      ++out.identities;
      int best = 0, total = 0, second_objects = 0;
      std::string best_truth;
      for (const auto& [truth, n] : counts) {
        total += n;
        if (n > best) best = n, best_truth = truth;
      }
      for (const auto& [truth, n] : counts) second_objects += truth != best_truth && n >= 2;
      out.detections += total;
      out.majority += best;
      out.wrong_merges += second_objects > 0;
      ++identities_per_truth[best_truth];
    }
    for (const auto& [truth, n] : identities_per_truth) out.split_objects += n > 1;
    out.true_objects += static_cast<int>(truths.size());
    out.most_remembered = std::max(out.most_remembered, truths_of.size());
    std::printf("  %-6s sequence %d (seed %llu): %zu true objects seen, %zu identities\n", condition.name.c_str(), s,
                static_cast<unsigned long long>(seed), truths.size(), truths_of.size());
    std::fflush(stdout);
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  RetainFreedFrameMemory();
  CLI::App app{"Identity resolution over generated sequences"};
  int sequences = 6, frames = 60, initial = 6, max_objects = 11, event_every = 6, width = 640, height = 480;
  double noise_mm = 5, noise_deg = 0.3;
  std::uint64_t seed = 500;
  std::vector<std::string> conditions = {"exact", "noisy", "none"};
  std::string pipeline = std::string(PERCAS_SOURCE_DIR) + "/pipelines/tabletop.yaml";
  app.add_option("--sequences", sequences, "sequences per pose condition")->check(CLI::Range(1, 1000));
  app.add_option("--frames", frames, "frames per sequence")->check(CLI::Range(2, 100000));
  app.add_option("--initial-objects", initial)->check(CLI::Range(1, 30));
  app.add_option("--max-objects", max_objects, "distinct objects per sequence")->check(CLI::Range(1, 30));
  app.add_option("--event-every", event_every, "frames between changes")->check(CLI::Range(0, 100000));
  app.add_option("--seed", seed);
  app.add_option("--width", width)->check(CLI::Range(64, 4096));
  app.add_option("--height", height)->check(CLI::Range(48, 4096));
  app.add_option("--pose-noise-mm", noise_mm, "the noisy condition's translation noise per axis")->check(CLI::Range(0.0, 1000.0));
  app.add_option("--pose-noise-deg", noise_deg, "the noisy condition's rotation noise per axis")->check(CLI::Range(0.0, 90.0));
  app.add_option("--conditions", conditions, "pose conditions to run: exact, noisy, none")
      ->check(CLI::IsMember({"exact", "noisy", "none"}));
  app.add_option("--pipeline", pipeline);
  std::vector<std::string> settings;
  app.add_option("--set", settings, "step.param=value overrides of the pipeline, as percas run --set takes them");
  CLI11_PARSE(app, argc, argv);
  try {
    Registry registry;
    registry.LoadDefaultPlugins();
    const double area = static_cast<double>(width) * height / (640.0 * 480.0);
    std::vector<std::string> overrides = {
        "planes.min_inliers=" + std::to_string(std::max(200, static_cast<int>(2000 * area))),
        "clusters.min_points=" + std::to_string(std::max(30, static_cast<int>(100 * area))),
        "flat_objects.min_points=" + std::to_string(std::max(30, static_cast<int>(100 * area)))};
    overrides.insert(overrides.end(), settings.begin(), settings.end());
    const PipelineConfig config = LoadPipeline(pipeline, registry, overrides);
    Run run{&config, &registry, {}, seed, sequences, std::getenv("PERCAS_BENCH_TRACE") != nullptr};
    run.options.width = width;
    run.options.height = height;
    run.options.frames = frames;
    run.options.initial_objects = initial;
    run.options.max_objects = max_objects;
    run.options.event_every = event_every;
    std::vector<std::pair<Condition, Figures>> results;
    for (const std::string& name : conditions) {
      Condition c{name};
      if (name == "noisy") c.noise_mm = noise_mm, c.noise_deg = noise_deg;
      if (name == "none") c.poses = false;
      results.emplace_back(c, RunCondition(run, c));
    }
    std::printf("\nidentity resolution on %d sequences x %d frames per condition (%dx%d, up to %d objects, a change every "
                "%d frames):\n",
                sequences, frames, width, height, max_objects, event_every);
    std::printf("  %-22s %8s %10s %8s %8s %7s %9s %12s\n", "camera poses", "objects", "identities", "obj/id", "purity",
                "merges", "warned", "step ms p50/p95");
    for (const auto& [c, f] : results) {
      char label[64];
      if (c.name == "noisy") {
        std::snprintf(label, sizeof label, "noisy %.0f mm / %.1f deg", c.noise_mm, c.noise_deg);
      } else {
        std::snprintf(label, sizeof label, "%s", c.name == "exact" ? "exact" : "none");
      }
      std::printf("  %-22s %8d %10d %8.3f %8.3f %7d %4d/%-4d %6.3f/%.3f\n", label, f.true_objects, f.identities,
                  f.identities ? static_cast<double>(f.true_objects) / f.identities : 0.0,
                  f.detections ? static_cast<double>(f.majority) / static_cast<double>(f.detections) : 0.0,
                  f.wrong_merges, f.warned_frames, f.frames, Percentile(f.step_ms, 0.5), Percentile(f.step_ms, 0.95));
    }
    std::printf("  targets: exact and noisy >= 0.90 obj/id, purity >= 0.97, 0 merges; none >= 0.85, >= 0.95, 0 merges "
                "(or warnings and 0 merges); PERCAP 0.57\n");
    std::printf("  tracker alone without poses (motion estimate included), 20 remembered and 11 seen: %.1f us "
                "(target <= 3 ms)\n",
                ResolutionMicroseconds(20, 11));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "percas_bench_identity: %s\n", e.what());
    return 1;
  }
  return 0;
}
