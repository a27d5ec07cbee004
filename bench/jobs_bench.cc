// The job queue's costs on the embedded store (docs/workers.md, issue 17's
// targets): enqueueing, a claim and completion per job, and how a
// CPU-bound queue's throughput scales with workers.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <thread>
#include <vector>

#include "percas/annotator/services.h"
#include "percas/memory/perceptual_memory.h"

namespace {

using Clock = std::chrono::steady_clock;
using percas::JobSpec;

double Ms(Clock::duration d) {
  return std::chrono::duration<double, std::milli>(d).count();
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty())
    return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
}

// A new, empty queue: a file under `dir`, or a database of its own on the
// server `mongodb` names.
std::string Fresh(const std::string &dir, const std::string &mongodb,
                  const std::string &name) {
  if (!mongodb.empty()) {
    const auto slash = mongodb.find('/', mongodb.find("://") + 3);
    return (slash == std::string::npos ? mongodb : mongodb.substr(0, slash)) +
           "/percas_bench_jobs_" + name + "_" +
           std::to_string(percas::SystemClockNs() % 1000000000);
  }
  const std::string path = dir + "/" + name + ".db";
  for (const char *suffix : {"", "-wal", "-shm"})
    std::filesystem::remove(path + suffix);
  return path;
}

void Enqueue(percas::PerceptualMemory &memory, int jobs) {
  for (int i = 0; i < jobs; ++i) {
    memory.EnqueueJob(
        JobSpec{"bench", "step", "scene_" + std::to_string(i), "", 0},
        percas::SystemClockNs());
  }
}

// Drains the queue with `workers` threads (a connection each), each job
// `work_ms` of CPU; returns the seconds it took.
double Drain(const std::string &path, int workers, double work_ms,
             std::vector<double> *overhead_ms) {
  const auto start = Clock::now();
  std::vector<std::thread> threads;
  std::vector<std::vector<double>> overheads(static_cast<std::size_t>(workers));
  for (int w = 0; w < workers; ++w) {
    threads.emplace_back([&, w] {
      auto memory = percas::OpenMemory(path);
      const std::string me = "w" + std::to_string(w);
      for (;;) {
        const auto t0 = Clock::now();
        const auto job = memory->ClaimJob(me, {"bench"}, 60'000'000'000,
                                          percas::SystemClockNs());
        const auto t1 = Clock::now();
        if (!job)
          return;
        volatile double sink = 0;
        while (Ms(Clock::now() - t1) < work_ms)
          sink = sink + 1;
        const auto t2 = Clock::now();
        memory->CompleteJob(job->id, me, percas::SystemClockNs());
        overheads[static_cast<std::size_t>(w)].push_back(Ms(t1 - t0) +
                                                         Ms(Clock::now() - t2));
      }
    });
  }
  for (auto &t : threads)
    t.join();
  if (overhead_ms) {
    for (const auto &o : overheads)
      overhead_ms->insert(overhead_ms->end(), o.begin(), o.end());
  }
  return std::chrono::duration<double>(Clock::now() - start).count();
}

} // namespace

int main(int argc, char **argv) {
  CLI::App app("job queue costs on the embedded store");
  int jobs = 2000;
  int cpu_jobs = 200;
  double work_ms = 20;
  std::string dir =
      (std::filesystem::temp_directory_path() / "percas_bench_jobs").string();
  app.add_option("--jobs", jobs, "jobs enqueued and drained without work")
      ->capture_default_str();
  app.add_option("--cpu-jobs", cpu_jobs,
                 "jobs of --work-ms CPU each, for the scaling figure")
      ->capture_default_str();
  app.add_option("--work-ms", work_ms, "CPU time per job in the scaling figure")
      ->capture_default_str();
  app.add_option("--dir", dir, "scratch directory")->capture_default_str();
  std::string mongodb;
  app.add_option(
      "--mongodb", mongodb,
      "measure on this MongoDB server instead (a database per measure)");
  CLI11_PARSE(app, argc, argv);
  std::filesystem::create_directories(dir);

  {
    // Warm-up: the first transactions pay for page faults and file growth.
    auto warm = percas::OpenMemory(Fresh(dir, mongodb, "warm"));
    Enqueue(*warm, 200);
  }
  const std::string path = Fresh(dir, mongodb, "queue");
  auto memory = percas::OpenMemory(path);
  const auto start = Clock::now();
  Enqueue(*memory, jobs);
  const double enqueue_us = Ms(Clock::now() - start) * 1000 / jobs;
  std::vector<double> overhead;
  Drain(path, 1, 0, &overhead);
  std::printf("| measure | value |\n|---|---|\n");
  std::printf("| enqueue, mean per job | %.1f µs |\n", enqueue_us);
  std::printf("| claim + complete, p50 per job | %.3f ms |\n",
              Percentile(overhead, 0.5));
  std::printf("| claim + complete, p95 per job | %.3f ms |\n",
              Percentile(overhead, 0.95));

  double seconds[2] = {0, 0};
  for (int workers = 1; workers <= 2; ++workers) {
    const std::string cpu =
        Fresh(dir, mongodb, "cpu_" + std::to_string(workers));
    {
      auto queue = percas::OpenMemory(cpu);
      Enqueue(*queue, cpu_jobs);
    }
    seconds[workers - 1] = Drain(cpu, workers, work_ms, nullptr);
    std::printf(
        "| %d worker(s), %d jobs of %.0f ms CPU | %.2f s, %.1f jobs/s |\n",
        workers, cpu_jobs, work_ms, seconds[workers - 1],
        cpu_jobs / seconds[workers - 1]);
  }
  std::printf("| 2 workers / 1 worker throughput | %.2f× |\n",
              seconds[0] / seconds[1]);
  return 0;
}
