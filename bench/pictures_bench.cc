// What seeing costs: drawing an overlay per VGA frame (and writing it), a
// run with --overlay against one without, and the memory browser's answers
// over real HTTP for a memory of 10^4 remembered objects.
//
//   percas_bench_pictures [--frames 20] [--objects 10000] [--requests 30]
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include "bench_objects.h"
#include "percas/engine.h"
#include "percas/io/image_io.h"
#include "percas/memory/perceptual_memory.h"
#include "percas/pipeline/pipeline_loader.h"
#include "percas/registry.h"
#include "percas/render/overlay.h"
#include "percas/synth/scene_generator.h"
#include "percentile.h"
// After Eigen: resolv.h, which httplib pulls in, defines `_res`.
#include <httplib.h>

namespace {

using namespace percas;
using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

double Ms(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }

void Report(const char* what, const std::vector<double>& ms) {
  std::printf("  %-44s p50 %7.2f ms  p95 %7.2f ms  (n=%zu)\n", what, bench::Percentile(ms, 0.5), bench::Percentile(ms, 0.95),
              ms.size());
}

int Shell(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Wall time of `percas run` over the frames, best of `repeats`.
double RunSeconds(const std::string& cli, const std::string& frames, const std::string& extra, int repeats) {
  double best = 1e30;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = Clock::now();
    if (Shell(cli + " run tabletop -i " + frames + " -o /dev/null -q " + extra) != 0) {
      std::fprintf(stderr, "percas run failed\n");
      std::exit(1);
    }
    best = std::min(best, Ms(t0, Clock::now()) / 1000);
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"percas_bench_pictures: overlay drawing, --overlay in a run, the web browser's API"};
  int frames = 20, objects = 10000, requests = 30;
  app.add_option("--frames", frames, "VGA frames drawn and run");
  app.add_option("--objects", objects, "remembered objects in the served memory");
  app.add_option("--requests", requests, "requests per endpoint");
  CLI11_PARSE(app, argc, argv);
  const std::string cli = PERCAS_CLI;
  const fs::path dir = fs::temp_directory_path() / ("percas_bench_pictures_" + std::to_string(getpid()));
  fs::create_directories(dir);

  // --- drawing ---------------------------------------------------------------
  Registry registry;
  registry.LoadDefaultPlugins();
  Engine engine(LoadPipeline(std::string(PERCAS_SOURCE_DIR) + "/pipelines/tabletop.yaml", registry), registry);
  std::vector<double> draw_ms, write_ms, jpeg_ms;
  std::size_t hypotheses = 0;
  for (int f = 0; f < frames; ++f) {
    const synth::RenderedFrame frame = synth::Render(synth::RandomScene(static_cast<std::uint64_t>(100 + f)));
    Cas cas;
    cas.cloud() = frame.cloud;
    cas.color() = frame.color;
    engine.Process(cas);
    hypotheses += cas.hypotheses().size();
    // Each frame drawn 5 times; the first frames pay page faults.
    for (int k = 0; k < 5; ++k) {
      const auto t0 = Clock::now();
      const Image picture = DrawOverlay(OverlaySceneOf(cas));
      const auto t1 = Clock::now();
      WriteImage((dir / "overlay.png").string(), picture);
      const auto t2 = Clock::now();
      WriteImage((dir / "overlay.jpg").string(), picture);
      const auto t3 = Clock::now();
      if (f >= 2) draw_ms.push_back(Ms(t0, t1)), write_ms.push_back(Ms(t1, t2)), jpeg_ms.push_back(Ms(t2, t3));
    }
  }
  std::printf("overlay of a 640x480 frame (%.1f hypotheses on average), 1 thread:\n",
              static_cast<double>(hypotheses) / std::max(frames, 1));
  Report("OverlaySceneOf + DrawOverlay", draw_ms);
  Report("WriteImage (PNG)", write_ms);
  Report("WriteImage (JPEG)", jpeg_ms);

  // --- a run with and without --overlay ------------------------------------------
  const std::string frames_dir = (dir / "frames").string();
  Shell(cli + " synth --out " + frames_dir + " --frames " + std::to_string(frames) + " --seed 9 > /dev/null");
  RunSeconds(cli, frames_dir + "/rgbd", "", 1);  // warm the page cache
  const double plain = RunSeconds(cli, frames_dir + "/rgbd", "", 3);
  const double png = RunSeconds(cli, frames_dir + "/rgbd", "--overlay " + (dir / "overlays").string(), 3);
  const double jpg = RunSeconds(cli, frames_dir + "/rgbd", "--overlay-format jpg --overlay " + (dir / "overlays").string(), 3);
  std::printf("percas run tabletop over %d VGA frames (wall, best of 3):\n", frames);
  std::printf("  %-44s %7.2f ms per frame\n", "without --overlay", plain * 1000 / frames);
  std::printf("  %-44s %7.2f ms per frame (+%.2f ms)\n", "with --overlay (PNG)", png * 1000 / frames,
              (png - plain) * 1000 / frames);
  std::printf("  %-44s %7.2f ms per frame (+%.2f ms)\n", "with --overlay --overlay-format jpg", jpg * 1000 / frames,
              (jpg - plain) * 1000 / frames);

  // --- the memory browser ----------------------------------------------------------
  const std::string memory = "sqlite:" + (dir / "memory.db").string();
  Shell(cli + " run tabletop -i " + frames_dir + "/rgbd -o /dev/null -q --memory " + memory);
  {
    auto store = OpenMemory(memory);
    std::mt19937_64 rng(7);
    std::vector<StoredObject> batch;
    for (int i = 0; i < objects; ++i) {
      batch.push_back(bench::MakeObject(1000000 + i, rng));
      if (batch.size() == 1000) store->PutObjects(batch), batch.clear();
    }
    if (!batch.empty()) store->PutObjects(batch);
  }
  const std::string log = (dir / "serve.log").string();
  const pid_t server = fork();
  if (server == 0) {
    const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, STDERR_FILENO);
    execl(cli.c_str(), cli.c_str(), "serve", memory.c_str(), "--port", "0", static_cast<char*>(nullptr));
    _exit(127);
  }
  int port = 0;
  for (int i = 0; i < 200 && port == 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    std::ifstream in(log);
    const std::string text((std::istreambuf_iterator<char>(in)), {});
    if (const auto at = text.find("at http://127.0.0.1:"); at != std::string::npos) port = std::stoi(text.substr(at + 20));
  }
  if (port == 0) {
    std::fprintf(stderr, "percas serve did not start\n");
    return 1;
  }
  httplib::Client client("127.0.0.1", port);
  client.set_read_timeout(60, 0);
  auto timed = [&](const std::string& path, std::size_t* bytes) {
    const auto t0 = Clock::now();
    const auto r = client.Get(path.c_str());
    const double ms = Ms(t0, Clock::now());
    if (!r || r->status != 200) {
      std::fprintf(stderr, "GET %s failed\n", path.c_str());
      std::exit(1);
    }
    if (bytes) *bytes = r->body.size();
    return ms;
  };
  std::string scene_ids;
  std::vector<std::string> scenes;
  {
    const auto r = client.Get("/api/scenes");
    for (std::size_t at = r->body.find("\"id\":\""); at != std::string::npos; at = r->body.find("\"id\":\"", at + 1)) {
      scenes.push_back(r->body.substr(at + 6, 24));
    }
  }
  std::printf("percas serve over %d remembered objects and %zu scenes (HTTP on loopback, keep-alive):\n", objects, scenes.size());
  for (const auto& [what, path] : std::vector<std::pair<std::string, std::string>>{
           {"GET /api/objects?state=any", "/api/objects?state=any"},
           {"GET /api/objects (present)", "/api/objects"},
           {"GET /api/scenes", "/api/scenes"}}) {
    std::vector<double> ms;
    std::size_t bytes = 0;
    for (int i = 0; i < requests + 3; ++i) {
      const double t = timed(path, &bytes);
      if (i >= 3) ms.push_back(t);
    }
    char label[96];
    std::snprintf(label, sizeof label, "%s (%.0f kB)", what.c_str(), static_cast<double>(bytes) / 1000);
    Report(label, ms);
  }
  for (const auto& [what, query] : std::vector<std::pair<std::string, std::string>>{
           {"GET /api/scenes/{id}", ""},
           {"GET /api/scenes/{id}/image.png?overlay=1", "/image.png?overlay=1"},
           {"GET /api/scenes/{id}/image.png?width=160", "/image.png?overlay=1&labels=0&width=160"}}) {
    std::vector<double> ms;
    for (int i = 0; i < requests + 3; ++i) {
      const double t = timed("/api/scenes/" + scenes[static_cast<std::size_t>(i) % scenes.size()] + query, nullptr);
      if (i >= 3) ms.push_back(t);
    }
    Report(what.c_str(), ms);
  }
  kill(server, SIGTERM);
  waitpid(server, nullptr, 0);
  fs::remove_all(dir);
  return 0;
}
