// What remembering every frame costs the analysis loop: the tabletop
// pipeline's frame rate with the memory off and on (SQLite, the background
// writer `percas run` uses), in alternating rounds over the same frames.
// Frames are rendered before timing, so decoding is not measured.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "percas/cas/depth_cloud.h"
#include "percas/engine.h"
#include "percas/frame_memory.h"
#include "percas/memory/async_scene_writer.h"
#include "percas/memory/perceptual_memory.h"
#include "percas/pipeline/pipeline_loader.h"
#include "percas/registry.h"
#include "percentile.h"
#include "percas/synth/scene_generator.h"

using namespace percas;

namespace {

Cas FrameOf(synth::RenderedFrame frame, bool rgbd, std::uint64_t index) {
  Cas cas;
  cas.set_frame_index(index);
  cas.camera_to_world() = frame.spec.camera_to_world;
  if (rgbd) {
    // What the RGB-D source gives: the cloud is the depth image's.
    const CameraIntrinsics k = synth::KinectIntrinsics(frame.depth.width(), frame.depth.height());
    cas.cloud() = CloudFromDepth(frame.depth, k);
    ColorsFromImage(frame.color, cas.cloud()->colors());
    cas.intrinsics() = k;
    cas.color() = std::move(frame.color);
    cas.depth() = std::move(frame.depth);
  } else {
    cas.cloud() = std::move(frame.cloud);  // what a PCD file gives
  }
  return cas;
}

// A fresh CAS with the input's views: what the source hands each frame.
Cas CopyOfInput(const Cas& input) {
  Cas cas;
  cas.set_frame_index(input.frame_index());
  cas.cloud() = input.cloud();
  cas.color() = input.color();
  cas.depth() = input.depth();
  cas.intrinsics() = input.intrinsics();
  cas.camera_to_world() = input.camera_to_world();
  return cas;
}

void RemoveDatabase(const std::string& path) {
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path + suffix);
}

}  // namespace

int main(int argc, char** argv) {
  RetainFreedFrameMemory();
  CLI::App app{"Frame rate of the tabletop pipeline with the perceptual memory off and on"};
  int frames = 30;
  int rounds = 3;
  std::string source = "rgbd";
  std::string pipeline = std::string(PERCAS_SOURCE_DIR) + "/pipelines/tabletop.yaml";
  std::string db = (std::filesystem::temp_directory_path() / "percas_bench_memory_cost.db").string();
  std::vector<std::string> store;
  app.add_option("--frames", frames, "VGA frames per round")->check(CLI::Range(2, 1000));
  app.add_option("--rounds", rounds, "rounds each with the memory off and on")->check(CLI::Range(1, 20));
  app.add_option("--source", source, "frames as the rgbd or the pcd source gives them")
      ->check(CLI::IsMember({"rgbd", "pcd"}));
  app.add_option("--pipeline", pipeline, "pipeline descriptor");
  app.add_option("--db", db, "SQLite file to store into (removed before and after)");
  app.add_option("--store", store, "derived views to store too (normals, labels)")
      ->delimiter(',')
      ->check(CLI::IsMember({"normals", "labels"}));
  CLI11_PARSE(app, argc, argv);

  try {
    Registry registry;
    registry.LoadDefaultPlugins();
    Engine engine(LoadPipeline(pipeline, registry), registry);
    SceneCodecOptions codec;
    for (const auto& view : store) {
      codec.store_normals |= view == "normals";
      codec.store_labels |= view == "labels";
    }
    std::vector<Cas> inputs;
    for (int i = 0; i < frames; ++i) {
      inputs.push_back(FrameOf(synth::Render(synth::RandomScene(20000 + static_cast<std::uint64_t>(i))),
                               source == "rgbd", static_cast<std::uint64_t>(i)));
    }
    // Warm-up: the first frames of a run pay page faults.
    for (int w = 0; w < 3; ++w) {
      Cas cas = CopyOfInput(inputs[static_cast<std::size_t>(w) % inputs.size()]);
      engine.Process(cas);
    }

    std::vector<double> off_fps, on_fps;
    double stored_mb = 0;
    for (int round = 0; round < 2 * rounds; ++round) {
      const bool on = round % 2 == 1;
      RemoveDatabase(db);
      std::unique_ptr<PerceptualMemory> memory;
      std::unique_ptr<AsyncSceneWriter> writer;
      if (on) {
        memory = OpenMemory("sqlite:" + db);
        AsyncWriterOptions options;
        options.capacity = 1;  // as `percas run` uses for the embedded store
        writer = std::make_unique<AsyncSceneWriter>(*memory, options);
      }
      std::size_t bytes = 0;
      double encode_ms = 0, submit_ms = 0;
      const auto start = std::chrono::steady_clock::now();
      for (const Cas& input : inputs) {
        Cas cas = CopyOfInput(input);
        const FrameResult result = engine.Process(cas);
        if (writer) {
          SceneInfo info;
          info.pipeline = "tabletop";
          info.timings = result.timings;
          const auto t0 = std::chrono::steady_clock::now();
          EncodedDocument document = EncodeSceneDocument(cas, std::move(info), codec);
          const auto t1 = std::chrono::steady_clock::now();
          bytes += document.bson.size();
          writer->Submit(std::move(document));
          encode_ms += std::chrono::duration<double, std::milli>(t1 - t0).count();
          submit_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count();
        }
      }
      if (writer) writer->Close();  // the rate includes draining the queue
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      (on ? on_fps : off_fps).push_back(frames / seconds);
      if (on) stored_mb = static_cast<double>(bytes) / frames / 1e6;
      std::printf("round %d, memory %-3s %6.2f frames/s", round / 2 + 1, on ? "on" : "off", frames / seconds);
      if (on) std::printf(" (encoding %.2f ms, waiting for the writer %.2f ms a frame)", encode_ms / frames, submit_ms / frames);
      std::printf("\n");
      writer.reset();
      memory.reset();
    }
    RemoveDatabase(db);
    const double off = bench::Percentile(off_fps, 0.5), on = bench::Percentile(on_fps, 0.5);
    std::printf("\n%d %s frames (640x480), %s, %d rounds each:\n", frames, source.c_str(),
                std::filesystem::path(pipeline).filename().c_str(), rounds);
    std::printf("  memory off      %6.2f frames/s (median)\n", off);
    std::printf("  memory sqlite:  %6.2f frames/s (median), %.2f MB stored per frame\n", on, stored_mb);
    std::printf("  cost            %5.1f %% of the frame rate (target < 10 %%)\n", 100.0 * (off - on) / off);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "percas_bench_memory_cost: %s\n", e.what());
    return 1;
  }
  return 0;
}
