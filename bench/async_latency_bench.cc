// From an object's first sighting to its asynchronous result in memory
// (docs/workers.md, issue 17's target: PSORR's result ≤ 1 s p95 with one
// worker while the frame loop runs). End to end through the CLI, as users
// run it: `percas synth --workpieces` frames and a model library, then
// `percas worker` started beside `percas run` of the recognition pipeline
// with its `psorr` step asynchronous per new object. Each job's wait, from
// enqueueing (right after the scene that first shows the object is stored)
// to done, is read from the memory. Prints figures only.
//
//   build/bin/percas_bench_async_latency --frames 12
#include <CLI/CLI.hpp>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "percentile.h"
#include "percas/annotator/services.h"
#include "percas/error.h"
#include "percas/memory/perceptual_memory.h"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using percas::bench::Percentile;

pid_t Spawn(const std::vector<std::string>& args, const std::string& log) {
  std::vector<std::string> all = args;
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_addopen(&actions, 2, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) throw percas::IoError("cannot start " + args.front());
  return pid;
}

// Runs to the end; throws with the log's name when it fails.
void Run(const std::vector<std::string>& args, const std::string& log) {
  int status = 0;
  waitpid(Spawn(args, log), &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    throw percas::IoError(args[0] + " " + args[1] + " failed; see " + log);
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"From an object's first sighting to its asynchronous PSORR result, one worker beside the frame loop"};
  int frames = 12;
  int poll_ms = 50;
  double worker_head_start_s = 0.25;
  std::string work = (fs::temp_directory_path() / "percas_bench_async_latency").string();
  std::string percas = std::string(PERCAS_BINARY_DIR) + "/bin/percas";
  app.add_option("--frames", frames, "generated workpiece frames in the loop")->check(CLI::Range(1, 10000))->capture_default_str();
  app.add_option("--poll-ms", poll_ms, "the worker's polling interval")->check(CLI::Range(1, 60000))->capture_default_str();
  app.add_option("--worker-delay", worker_head_start_s, "seconds the loop runs before the worker starts")
      ->check(CLI::Range(0.0, 60.0))
      ->capture_default_str();
  app.add_option("--work", work, "directory for frames, library and memory")->capture_default_str();
  app.add_option("--percas", percas, "the percas CLI")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  try {
    fs::remove_all(work);
    fs::create_directories(work);
    const std::string log = work + "/log.txt";
    Run({percas, "synth", "--workpieces", "-n", std::to_string(frames), "--seed", "1000", "-o", work}, log);
    const std::string library = work + "/lib.psorr";
    for (const char* name : {"l_bracket", "flanged_shaft", "boss_block"}) {
      Run({percas, "model", "add", library, name, work + "/models/" + name + ".obj"}, log);
    }
    const std::string memory = work + "/memory.db";
    const std::string pipeline = work + "/recognition_async.yaml";
    std::ofstream(pipeline) << "extends: recognition\nname: recognition_async\n"
                               "memory: {uri: \"sqlite:"
                            << memory
                            << "\", store: [normals]}\n"
                               "steps:\n  - name: psorr\n    async: true\n    trigger: new_object\n"
                               "    params: {library: "
                            << library
                            << "}\n"
                               "  - annotator: GeometryAnnotator\n  - annotator: IdentityResolution\n";

    const auto start = Clock::now();
    const pid_t loop = Spawn({percas, "run", pipeline, "-i", work + "/pcd", "-q", "-o", work + "/loop.jsonl"}, log);
    std::this_thread::sleep_for(std::chrono::duration<double>(worker_head_start_s));
    const pid_t worker = Spawn({percas, "worker", memory, "-p", pipeline, "--poll-ms", std::to_string(poll_ms), "-q"}, log);
    int status = 0;
    waitpid(loop, &status, 0);
    const double loop_s = std::chrono::duration<double>(Clock::now() - start).count();
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      kill(worker, SIGTERM);
      waitpid(worker, nullptr, 0);
      throw percas::IoError("percas run failed; see " + log);
    }
    // The worker drains what the loop left, then is told to stop.
    const auto store = percas::OpenMemory(memory);
    for (const auto deadline = Clock::now() + std::chrono::minutes(5);;) {
      const percas::JobStats stats = store->JobsStats(percas::SystemClockNs());
      if (stats.queued == 0 && stats.leased == 0) break;
      if (Clock::now() > deadline) {
        kill(worker, SIGTERM);
        throw percas::IoError("the worker did not drain the queue in 5 minutes; see " + log);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    kill(worker, SIGTERM);
    waitpid(worker, nullptr, 0);

    std::vector<double> wait_ms, run_ms;
    int quarantined = 0;
    for (const auto& job : store->ListJobs()) {
      if (job.state == percas::JobState::kQuarantined) ++quarantined;
      if (job.state != percas::JobState::kDone) continue;
      wait_ms.push_back(static_cast<double>(job.finished_ns - job.enqueued_ns) / 1e6);
      run_ms.push_back(static_cast<double>(job.finished_ns - job.started_ns) / 1e6);
    }
    int models = 0;
    for (const auto& object : store->ListObjects()) {
      models += std::any_of(object.attributes.begin(), object.attributes.end(),
                            [](const auto& a) { return a.key == "model"; });
    }
    std::printf("asynchronous PSORR per new object: %d generated workpiece frames, the loop %.2f s, one worker "
                "(--poll-ms %d) started %.2f s after it\n",
                frames, loop_s, poll_ms, worker_head_start_s);
    std::printf("%-34s %8s %8s %8s %6s\n", "figure", "p50", "p95", "max", "jobs");
    std::printf("%-34s %8.0f %8.0f %8.0f %6zu\n", "first sighting -> result, ms", Percentile(wait_ms, 0.5),
                Percentile(wait_ms, 0.95), Percentile(wait_ms, 1.0), wait_ms.size());
    std::printf("%-34s %8.0f %8.0f %8.0f %6zu\n", "claim -> result (the step), ms", Percentile(run_ms, 0.5),
                Percentile(run_ms, 0.95), Percentile(run_ms, 1.0), run_ms.size());
    std::printf("quarantined jobs: %d; remembered objects with a model: %d\n", quarantined, models);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "percas_bench_async_latency: %s\n", e.what());
    return 1;
  }
  return 0;
}
