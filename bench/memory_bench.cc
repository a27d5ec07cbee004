// Cost of remembering a frame: BSON encoding, and storing into the
// embedded SQLite store, for a 640×480 frame with colour, depth, a cloud
// with normals and ten hypotheses with annotations. `source:1` frames have
// the RGB-D source's cloud (rebuilt from depth, so stored as a reference);
// `source:0` frames a cloud that is not their depth image's, as from a PCD.
#include <benchmark/benchmark.h>

#include <filesystem>

#include "percas/cas/depth_cloud.h"
#include "percas/memory/perceptual_memory.h"
#include "percas/typesystem/color_labels.h"
#include "percas/typesystem/oriented_box.h"
#include "percas/synth/scene_generator.h"

namespace {

percas::Cas VgaFrame(bool rgbd) {
  percas::synth::RenderedFrame frame = percas::synth::Render(percas::synth::RandomScene(4242));
  percas::Cas cas;
  if (rgbd) {
    const auto k = percas::synth::KinectIntrinsics(frame.depth.width(), frame.depth.height());
    cas.cloud() = percas::CloudFromDepth(frame.depth, k);
    percas::ColorsFromImage(frame.color, cas.cloud()->colors());
    cas.intrinsics() = k;
  } else {
    cas.cloud() = std::move(frame.cloud);
  }
  cas.cloud()->EnableNormals();
  cas.color() = std::move(frame.color);
  cas.depth() = std::move(frame.depth);
  cas.camera_to_world() = frame.spec.camera_to_world;
  for (int h = 0; h < 10; ++h) {
    std::vector<int> indices(2000);
    for (int i = 0; i < 2000; ++i) indices[i] = h * 20000 + i;
    auto& hypothesis = cas.AddHypothesis(std::move(indices), {h * 10, 10, 40, 40});
    percas::ColorLabels colors;
    colors.colors = {percas::ColorName::kRed};
    colors.ratios = {0.9f};
    colors.hsv_histogram = percas::NumericArray::FromVector(std::vector<float>(192, 0.005f), {12, 4, 4});
    cas.Annotate(hypothesis, colors);
    cas.Annotate(hypothesis, percas::OrientedBox{});
  }
  return cas;
}

void BM_EncodeScene(benchmark::State& state) {
  const percas::Cas cas = VgaFrame(state.range(0) != 0);
  percas::SceneCodecOptions options;
  options.png_images = state.range(1) != 0;
  options.store_normals = state.range(2) != 0;
  std::size_t bytes = 0;
  for (auto _ : state) {
    const auto doc = percas::EncodeScene(cas, {}, options);
    bytes = doc.size();
    benchmark::DoNotOptimize(doc.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(bytes) * state.iterations());
  state.counters["MB_per_frame"] = static_cast<double>(bytes) / 1e6;
}
BENCHMARK(BM_EncodeScene)
    ->ArgNames({"rgbd", "png", "normals"})
    ->Args({1, 0, 0})
    ->Args({1, 1, 0})
    ->Args({0, 0, 0})
    ->Args({0, 0, 1})
    ->Unit(benchmark::kMillisecond);

void BM_StoreSceneSqlite(benchmark::State& state) {
  const percas::Cas cas = VgaFrame(state.range(0) != 0);
  const auto path = std::filesystem::temp_directory_path() / "percas_bench_memory.db";
  std::filesystem::remove(path);
  std::filesystem::remove(path.string() + "-wal");
  std::filesystem::remove(path.string() + "-shm");
  auto memory = percas::OpenMemory(path.string());
  const auto bytes = percas::EncodeScene(cas, {}).size();
  for (auto _ : state) memory->StoreScene(cas, {});
  state.SetBytesProcessed(static_cast<std::int64_t>(bytes) * state.iterations());
  state.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  memory.reset();
  std::filesystem::remove(path);
  std::filesystem::remove(path.string() + "-wal");
  std::filesystem::remove(path.string() + "-shm");
}
BENCHMARK(BM_StoreSceneSqlite)->ArgName("rgbd")->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
