#include <unistd.h>

#include <chrono>
#include <ctime>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "percas/engine.h"
#include "percas/error.h"
#include "frame_json.h"
#include "picture_writer.h"
#include "percas/io/frame_source.h"
#include "percas/io/image_io.h"
#include "percas/memory/memory_recorder.h"
#include "percas/memory/memory_source.h"
#include "percas/memory/perceptual_memory.h"
#include "percas/pipeline/pipeline_loader.h"
#include "percas/render/overlay.h"

namespace percas::cli {
namespace {

// A one-line progress bar on a terminal, plain lines otherwise.
class Progress {
 public:
  Progress(std::size_t total, bool quiet)
      : total_(total), quiet_(quiet), terminal_(isatty(STDERR_FILENO) != 0),
        start_(std::chrono::steady_clock::now()) {}

  void Frame(std::size_t done, const Cas& cas, const FrameResult& result) {
    if (quiet_) return;
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const double fps = seconds > 0 ? static_cast<double>(done) / seconds : 0.0;
    if (terminal_) {
      const int width = 30;
      const int filled = total_ ? static_cast<int>(width * done / total_) : width;
      std::fprintf(stderr, "\r[%s%s] %zu/%zu  %.1f frames/s  %.1f ms", std::string(filled, '#').c_str(),
                   std::string(width - filled, ' ').c_str(), done, total_, fps, result.total_ms);
      std::fflush(stderr);
    } else {
      // Frames are numbered from 0 everywhere: here, in skip messages and in the JSON lines.
      std::fprintf(stderr, "frame %llu (%zu of %zu) %s: %zu objects, %.1f ms%s\n",
                   static_cast<unsigned long long>(cas.frame_index()), done, total_, cas.source().c_str(),
                   cas.hypotheses().size(), result.total_ms, result.dropped ? " (dropped)" : "");
    }
  }
  void Message(const std::string& text) {
    if (terminal_ && !quiet_) std::fprintf(stderr, "\n");
    std::fprintf(stderr, "percas: %s\n", text.c_str());
  }
  void Finish() {
    if (terminal_ && !quiet_) std::fprintf(stderr, "\n");
  }

 private:
  std::size_t total_;
  bool quiet_;
  bool terminal_;
  std::chrono::steady_clock::time_point start_;
};

// "2026-12-13T23:12:19.694Z", "2026-12-13T23:12:19Z" or nanoseconds since the epoch.
std::int64_t ParseTime(const std::string& text, const char* option) {
  if (!text.empty() && text.find_first_not_of("0123456789-") == std::string::npos) {
    try {
      return std::stoll(text);
    } catch (const std::exception&) {
    }
  }
  std::tm tm{};
  const char* rest = strptime(text.c_str(), "%Y-%m-%dT%H:%M:%S", &tm);
  if (!rest) throw ConfigError(std::string(option) + " '" + text + "': expected ISO 8601 UTC or ns since the epoch");
  std::int64_t ns = static_cast<std::int64_t>(timegm(&tm)) * 1000000000LL;
  if (*rest == '.') {
    std::int64_t scale = 100000000;
    for (++rest; *rest >= '0' && *rest <= '9'; ++rest, scale /= 10) ns += (*rest - '0') * scale;
  }
  if (*rest == 'Z') ++rest;
  if (*rest) throw ConfigError(std::string(option) + " '" + text + "': unexpected '" + rest + "' (times are UTC)");
  return ns;
}

}  // namespace

int Run(const Registry& registry, const RunArguments& args) {
  // Everything is checked before the first frame is read.
  PipelineConfig config = LoadPipeline(args.pipeline, registry, args.overrides);
  std::unique_ptr<FrameSource> source;
  const bool replay = args.inputs.size() == 1 && IsMemoryUri(args.inputs.front());
  if (replay || config.source.type == SourceKind::kMemory) {
    const std::string uri = !args.inputs.empty() ? args.inputs.front() : config.source.path;
    if (args.inputs.size() > 1) throw ConfigError("--input: a replay reads exactly one memory");
    SceneQuery query;
    if (!args.from.empty()) query.from_ns = ParseTime(args.from, "--from");
    if (!args.to.empty()) query.to_ns = ParseTime(args.to, "--to");
    source = OpenMemorySource(uri, registry, query);
  } else {
    if (!args.from.empty() || !args.to.empty()) throw ConfigError("--from/--to: only a replay (--input sqlite:PATH) has times");
    source = OpenFrameSource(config.source, args.inputs);
  }
  if (args.masks_preview && args.masks.empty()) throw ConfigError("--masks-preview: give --masks DIR too");
  for (const auto& [dir, what] : {std::pair{args.masks, "mask"}, std::pair{args.overlay, "overlay"}}) {
    if (dir.empty()) continue;
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) throw IoError(dir + ": cannot create the " + what + " directory: " + ec.message());
  }
  std::ofstream file;
  if (!args.output.empty()) {
    file.open(args.output);
    if (!file) throw IoError(args.output + ": cannot open for writing");
  }
  std::ostream& out = args.output.empty() ? std::cout : file;

  const std::string memory_uri = args.memory.empty() ? config.memory : args.memory;
  std::unique_ptr<PerceptualMemory> memory;
  if (!memory_uri.empty()) memory = OpenMemory(memory_uri);
  std::vector<StepConfig> async_steps;
  for (const auto& step : config.steps) {
    if (step.async) async_steps.push_back(step);
  }
  if (!async_steps.empty() && !memory) {
    throw ConfigError(config.file + ": step '" + async_steps.front().name +
                      "' is asynchronous: its jobs go to a memory (--memory or the descriptor's memory:)");
  }

  RunOptions options;
  options.limit = args.limit;
  options.stop_on_read_error = config.source.stop_on_error;
  const std::size_t total = options.limit ? std::min(options.limit, source->size()) : source->size();
  Progress progress(total, args.quiet);
  // Storing runs on a background thread (MemoryRecorder).
  std::unique_ptr<MemoryRecorder> recorder;
  if (memory) {
    MemoryRecorderOptions recording;
    recording.pipeline = config.name;
    recording.pipeline_file = config.file;
    recording.codec.store_normals = config.memory_store_normals;
    recording.codec.store_labels = config.memory_store_labels;
    for (const auto& view : args.memory_store) {
      recording.codec.store_normals |= view == "normals";
      recording.codec.store_labels |= view == "labels";
    }
    recording.writer = DefaultWriterOptions(*memory, args.memory_spill.empty() ? "percas-spill.db" : args.memory_spill);
    recording.writer.report = [&progress](const std::string& m) { progress.Message("memory: " + m); };
    recording.async_steps = async_steps;
    // A store without a job queue says so before the first frame.
    if (!recording.async_steps.empty()) memory->ListJobs(JobState::kQueued);
    recorder = std::make_unique<MemoryRecorder>(*memory, std::move(recording));
  }
  // Steps that declare the memory service (IdentityResolution's belief
  // state) use the run's memory, opened once; their belief writes queue on
  // the recorder's writer thread behind the frames.
  Services services;
  services.memory = memory.get();
  if (recorder) services.put_object = [&recorder](const StoredObject& o) { recorder->RecordObject(o); };
  Engine engine(config, registry, services);
  std::unique_ptr<PictureWriter> overlays;
  // Its failures are reported from its thread (stderr lines, as the memory writer's).
  if (!args.overlay.empty()) overlays = std::make_unique<PictureWriter>([&](const std::string& m) { progress.Message(m); });
  std::size_t done = 0;
  std::size_t mask_errors = 0;  // masks and overlays not written
  // --profile: each annotator's time per run of its steps, from the second
  // frame on (the first pays for page faults and caches).
  std::map<std::string, std::string> annotator_of;
  for (const auto& step : config.steps) annotator_of[step.name] = step.annotator;
  std::map<std::string, std::pair<double, std::size_t>> profile;
  std::size_t profiled_frames = 0;

  const RunSummary summary = RunPipeline(
      engine, *source, options,
      [&](const Cas& cas, const FrameResult& result) {
        if (recorder) recorder->Record(cas, result);
        if (!args.profile.empty() && (done > 0 || total == 1)) {
          ++profiled_frames;
          for (const auto& t : result.timings) {
            auto& [ms, runs] = profile[annotator_of[t.step]];
            ms += t.ms;
            ++runs;
          }
        }
        out << FrameToJsonLine(cas, result) << "\n";
        out.flush();  // a crash later must not lose frames already analysed
        for (const auto& f : result.failures) progress.Message(f.message);
        const auto stem = std::filesystem::path(cas.source()).stem().string();
        if (!args.masks.empty() && cas.cloud()) {
          try {
            const Image mask = ObjectMask(cas);
            WriteImage((std::filesystem::path(args.masks) / (stem + ".png")).string(), mask);
            if (args.masks_preview) {
              WriteImage((std::filesystem::path(args.masks) / (stem + ".preview.png")).string(), MaskPreview(mask));
            }
          } catch (const Error& e) {
            ++mask_errors;
            progress.Message(e.what());
          }
        }
        if (overlays) {
          overlays->Write((std::filesystem::path(args.overlay) / (stem + "." + args.overlay_format)).string(),
                          DrawOverlay(OverlaySceneOf(cas)));
        }
        progress.Frame(++done, cas, result);
      },
      [&](std::size_t index, const std::string& message) {
        progress.Message("frame " + std::to_string(index) + " skipped: " + message);
      });
  for (const auto& f : engine.Close()) progress.Message(f.message);
  if (overlays) mask_errors += overlays->Finish();
  AsyncWriterSummary written;
  if (recorder) written = recorder->Close();
  progress.Finish();
  if (!out) throw IoError((args.output.empty() ? "stdout" : args.output) + ": write failed");
  if (!args.profile.empty()) {
    nlohmann::ordered_json doc;
    doc["pipeline"] = config.name;
    doc["frames"] = profiled_frames;
    nlohmann::ordered_json annotators = nlohmann::ordered_json::object();
    for (const auto& [annotator, sum] : profile) {
      annotators[annotator] = {{"mean_ms", sum.first / static_cast<double>(sum.second)}, {"runs", sum.second}};
    }
    doc["annotators"] = std::move(annotators);
    std::ofstream profile_file(args.profile);
    profile_file << doc.dump(2) << "\n";
    if (!profile_file) throw IoError(args.profile + ": cannot write the profile");
  }

  if (!args.quiet) {
    std::fprintf(stderr, "percas: %zu frames processed, %zu dropped, %zu unreadable, %zu step failures\n",
                 summary.frames_processed, summary.frames_dropped, summary.read_errors,
                 summary.step_failures);
    if (memory) {
      std::fprintf(stderr, "percas: %zu scenes stored in %s", written.stored, memory->uri().c_str());
      if (written.spilled) std::fprintf(stderr, ", %zu spilled to %s", written.spilled, recorder->spill_uri().c_str());
      if (written.failed) std::fprintf(stderr, ", %zu NOT stored", written.failed);
      if (written.objects_stored + written.objects_spilled + written.objects_failed > 0) {
        std::fprintf(stderr, "; %zu object beliefs stored", written.objects_stored);
        if (written.objects_spilled) std::fprintf(stderr, ", %zu spilled", written.objects_spilled);
        if (written.objects_failed) std::fprintf(stderr, ", %zu NOT stored", written.objects_failed);
      }
      std::fprintf(stderr, "\n");
    }
  }
  if ((recorder && !recorder->error().empty()) || written.failed > 0 || written.objects_failed > 0) {
    return kExitFailure;
  }
  if (summary.stopped) {
    std::fprintf(stderr, "percas: run stopped: %s\n", summary.stop_reason.c_str());
    return kExitFailure;
  }
  return summary.read_errors > 0 || mask_errors > 0 ? kExitFailure : kExitOk;
}

}  // namespace percas::cli
