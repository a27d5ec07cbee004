// Frame decoding and CAS overhead: what the engine pays per frame before
// any annotator runs. Run: build/bin/percas_bench_io
#include <benchmark/benchmark.h>

#include <filesystem>

#include "percas/io/pcd_io.h"
#include "percas/types/feature_json.h"
#include "percas/typesystem/plane.h"

namespace {

percas::PointCloud MakeVgaCloud() {
  percas::PointCloud cloud(640, 480);
  auto& colors = cloud.EnableColors();
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const float u = static_cast<float>(i % 640), v = static_cast<float>(i / 640);
    cloud.positions()[i] = Eigen::Vector3f((u - 320) / 525.f, (v - 240) / 525.f, 1.f + 0.001f * u);
    colors[i] = percas::Rgb{static_cast<std::uint8_t>(u), static_cast<std::uint8_t>(v), 7};
  }
  return cloud;
}

void BM_ReadPcd(benchmark::State& state, percas::PcdEncoding encoding) {
  const auto path = (std::filesystem::temp_directory_path() /
                     ("percas_bench_" + std::to_string(static_cast<int>(encoding)) + ".pcd"))
                        .string();
  percas::WritePcd(path, MakeVgaCloud(), encoding);
  percas::ReadPcd(path);  // warm the page cache: first reads are 2-3x slower
  for (auto _ : state) {
    auto cloud = percas::ReadPcd(path);
    benchmark::DoNotOptimize(cloud.positions().data());
  }
  state.SetItemsProcessed(state.iterations() * 640 * 480);
  std::filesystem::remove(path);
}
BENCHMARK_CAPTURE(BM_ReadPcd, binary, percas::PcdEncoding::kBinary)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ReadPcd, binary_compressed, percas::PcdEncoding::kBinaryCompressed)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ReadPcd, ascii, percas::PcdEncoding::kAscii)->Unit(benchmark::kMillisecond);

void BM_PlaneToJson(benchmark::State& state) {
  percas::Plane plane;
  plane.coefficients = Eigen::Vector4f(0, -1, 0, 0.4f);
  plane.hull.assign(64, Eigen::Vector3f(0.1f, 0.4f, 1.2f));
  for (auto _ : state) benchmark::DoNotOptimize(percas::FeaturesToJson(plane));
}
BENCHMARK(BM_PlaneToJson);

}  // namespace

BENCHMARK_MAIN();
