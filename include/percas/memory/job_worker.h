#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <string>

#include "percas/memory/job.h"
#include "percas/pipeline/pipeline_config.h"

namespace percas {

class PerceptualMemory;
class Registry;

struct WorkerOptions {
  std::string name;    // the lease owner; empty: host:pid
  int concurrency = 1; // jobs run at once, each on its own thread and engines
  std::chrono::milliseconds lease{
      10000};           // renewed at a third of it while a job runs
  int max_failures = 3; // then the job is quarantined with its error
  std::chrono::milliseconds retry_after{500}; // doubled per failure
  std::chrono::milliseconds poll{
      200};                // how often an idle worker looks for jobs
  bool until_idle = false; // return once no job can be claimed
  const std::atomic<bool> *stop =
      nullptr; // set (a signal): finish the jobs in hand, claim no more
  std::function<void(const std::string &)> report; // failures, lost leases
};

struct WorkerSummary {
  std::int64_t done = 0;
  std::int64_t failed = 0;      // attempts that failed (retried or quarantined)
  std::int64_t quarantined = 0; // by this worker's last failure of them
  std::int64_t lost =
      0; // leases that ran out while running (another worker has the job)
};

// Runs the asynchronous steps of `config` (docs/workers.md) on the jobs of
// its pipeline in `memory`: claims one, loads its stored scene (layers
// applied), runs the step on it, stores what the step added as a layer
// whose id is the job's (so a job run twice stores it once), merges the
// step's declared attributes into the beliefs of the objects it annotated,
// and marks the job done. A step that fails is retried after a growing
// pause, then quarantined with its message; the worker goes on. Throws
// ConfigError when `config` has no asynchronous step, or the memory keeps
// no job queue.
WorkerSummary RunWorker(PerceptualMemory &memory, const Registry &registry,
                        const PipelineConfig &config,
                        const WorkerOptions &options);

} // namespace percas
