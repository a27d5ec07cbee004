// percas worker and percas jobs: the asynchronous steps' side of the
// memory (docs/workers.md).
#include <csignal>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "percentile.h"
#include "percas/annotator/services.h"
#include "percas/error.h"
#include "percas/memory/job_worker.h"
#include "percas/memory/perceptual_memory.h"
#include "percas/pipeline/pipeline_loader.h"

namespace percas::cli {
namespace {

std::atomic<bool> g_stop{false};

extern "C" void OnStopSignal(int) { g_stop.store(true); }

} // namespace

int Worker(const Registry &registry, const WorkerArguments &args) {
  // SIGTERM and SIGINT: the jobs in hand are finished, no more are claimed.
  std::signal(SIGTERM, OnStopSignal);
  std::signal(SIGINT, OnStopSignal);
  const PipelineConfig config =
      LoadPipeline(args.pipeline, registry, args.overrides);
  const auto memory =
      OpenMemory(args.memory, MemoryAccess::kReadOnly); // it must exist
  auto store = OpenMemory(args.memory);
  WorkerOptions options;
  options.name = args.name;
  options.concurrency = args.concurrency;
  options.lease =
      std::chrono::milliseconds(static_cast<std::int64_t>(args.lease_s * 1000));
  options.max_failures = args.max_failures;
  options.poll = std::chrono::milliseconds(args.poll_ms);
  options.until_idle = args.until_idle;
  options.stop = &g_stop;
  options.report = [quiet = args.quiet](const std::string &m) {
    if (!quiet)
      std::cerr << "percas: worker " << m << "\n";
  };
  const WorkerSummary s = RunWorker(*store, registry, config, options);
  if (!args.quiet) {
    std::fprintf(
        stderr,
        "percas: worker: %lld jobs done, %lld failed (%lld quarantined), %lld "
        "leases lost\n",
        static_cast<long long>(s.done), static_cast<long long>(s.failed),
        static_cast<long long>(s.quarantined), static_cast<long long>(s.lost));
  }
  return kExitOk;
}

int Jobs(const JobsArguments &args) {
  const bool writes = args.action == "retry" || args.action == "purge";
  const auto memory = OpenMemory(args.memory, MemoryAccess::kReadOnly);
  if (args.action == "stats") {
    const JobStats s = memory->JobsStats(SystemClockNs());
    nlohmann::ordered_json out;
    out["queued"] = s.queued;
    out["leased"] = s.leased;
    out["expired_leases"] = s.expired;
    out["done"] = s.done;
    out["quarantined"] = s.quarantined;
    out["wait_ms"] = {{"p50", Percentile(s.wait_ms, 0.5)},
                      {"p95", Percentile(s.wait_ms, 0.95)}};
    out["run_ms"] = {{"p50", Percentile(s.run_ms, 0.5)},
                     {"p95", Percentile(s.run_ms, 0.95)}};
    nlohmann::ordered_json workers = nlohmann::ordered_json::object();
    for (const auto &[name, n] : s.done_by_worker)
      workers[name] = n;
    out["done_by_worker"] = std::move(workers);
    std::cout << out.dump() << "\n";
    return kExitOk;
  }
  if (args.action == "ls") {
    std::optional<JobState> state;
    if (!args.state.empty()) {
      state = JobStateNamed(args.state);
      if (!state)
        throw ConfigError("--state: '" + args.state +
                          "' (expected queued, leased, done or quarantined)");
    }
    for (const Job &j : memory->ListJobs(state)) {
      nlohmann::ordered_json line = {{"id", j.id},
                                     {"state", EnumName(j.state)},
                                     {"pipeline", j.spec.pipeline},
                                     {"step", j.spec.step},
                                     {"scene", j.spec.scene_id},
                                     {"object", j.spec.object_id},
                                     {"priority", j.spec.priority},
                                     {"attempts", j.attempts},
                                     {"failures", j.failures},
                                     {"worker", j.lease_owner},
                                     {"error", j.last_error}};
      std::cout << line.dump() << "\n";
    }
    return kExitOk;
  }
  if (writes) {
    auto store = OpenMemory(args.memory);
    const std::int64_t n = args.action == "retry"
                               ? store->RetryQuarantinedJobs(SystemClockNs())
                               : store->PurgeDoneJobs();
    std::cerr << "percas: " << n
              << (args.action == "retry" ? " quarantined jobs queued again\n"
                                         : " done jobs removed\n");
    return kExitOk;
  }
  throw ConfigError("jobs: '" + args.action +
                    "' (expected stats, ls, retry or purge)");
}

} // namespace percas::cli
