// The job queue's store-independent parts: job identities, and the
// refusal of stores that keep no queue.
#include <algorithm>
#include <cstdio>
#include <map>
#include <thread>

#include "fnv1a.h"
#include "percas/error.h"
#include "percas/memory/job.h"
#include "percas/memory/perceptual_memory.h"

namespace percas {
namespace {

[[noreturn]] void NoQueue(const PerceptualMemory &memory) {
  throw ConfigError(memory.uri() +
                    ": this store keeps no job queue (asynchronous steps need "
                    "the embedded store or MongoDB)");
}

// JobsStats from every job.
JobStats SummarizeJobs(const std::vector<Job> &jobs, std::int64_t now_ns) {
  JobStats stats;
  std::map<std::string, std::int64_t> by_worker;
  for (const Job &j : jobs) {
    switch (j.state) {
    case JobState::kQueued:
      ++stats.queued;
      break;
    case JobState::kLeased:
      ++stats.leased;
      stats.expired += j.lease_expires_ns < now_ns;
      break;
    case JobState::kDone:
      ++stats.done;
      stats.wait_ms.push_back(
          static_cast<double>(j.finished_ns - j.enqueued_ns) * 1e-6);
      stats.run_ms.push_back(static_cast<double>(j.finished_ns - j.started_ns) *
                             1e-6);
      ++by_worker[j.lease_owner];
      break;
    case JobState::kQuarantined:
      ++stats.quarantined;
      break;
    }
  }
  stats.done_by_worker.assign(by_worker.begin(), by_worker.end());
  return stats;
}

} // namespace

std::optional<JobState> JobStateNamed(std::string_view name) {
  const auto &names = PercasEnumNames(JobState{});
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end())
    return std::nullopt;
  return static_cast<JobState>(it - names.begin());
}

std::string JobId(const JobSpec &spec) {
  // Unit separators keep "a|b" + "c" apart from "a" + "b|c".
  std::string key = spec.pipeline + '\x1f' + spec.step + '\x1f' +
                    (spec.object_id.empty() ? "scene:" + spec.scene_id
                                            : "object:" + spec.object_id);
  if (spec.per_scene && !spec.object_id.empty())
    key += "\x1fscene:" + spec.scene_id;
  // Two bases give 96 independent-enough bits.
  char hex[25];
  std::snprintf(
      hex, sizeof hex, "%016llx%08llx",
      static_cast<unsigned long long>(detail::Fnv1a(key)),
      static_cast<unsigned long long>(detail::Fnv1a(key, 0x84222325cbf29ce4ULL) &
                                      0xffffffffULL));
  return hex;
}

bool PerceptualMemory::EnqueueJob(const JobSpec &, std::int64_t) {
  NoQueue(*this);
}
std::optional<Job> PerceptualMemory::ClaimJob(const std::string &,
                                              const std::vector<std::string> &,
                                              std::int64_t, std::int64_t) {
  NoQueue(*this);
}
bool PerceptualMemory::RenewJob(const std::string &, const std::string &,
                                std::int64_t, std::int64_t) {
  NoQueue(*this);
}
bool PerceptualMemory::CompleteJob(const std::string &, const std::string &,
                                   std::int64_t) {
  NoQueue(*this);
}
bool PerceptualMemory::FailJob(const std::string &, const std::string &,
                               const std::string &, std::int64_t, int,
                               std::int64_t) {
  NoQueue(*this);
}
bool PerceptualMemory::ReleaseJob(const std::string &, const std::string &) {
  NoQueue(*this);
}
std::vector<Job> PerceptualMemory::ListJobs(std::optional<JobState>) const {
  NoQueue(*this);
}
std::optional<Job> PerceptualMemory::FindJob(const std::string &id) const {
  for (auto &job : ListJobs(std::nullopt)) {
    if (job.id == id)
      return std::move(job);
  }
  return std::nullopt;
}
// Every store so far counts the jobs it lists (ListJobs says when there is
// no queue).
JobStats PerceptualMemory::JobsStats(std::int64_t now_ns) const {
  return SummarizeJobs(ListJobs(std::nullopt), now_ns);
}
std::int64_t PerceptualMemory::RetryQuarantinedJobs(std::int64_t) {
  NoQueue(*this);
}
std::int64_t PerceptualMemory::PurgeDoneJobs() { NoQueue(*this); }

void JobWakeup::Wait(std::chrono::milliseconds timeout) {
  std::this_thread::sleep_for(timeout);
}
std::unique_ptr<JobWakeup> PerceptualMemory::WatchJobs() const {
  return std::make_unique<JobWakeup>();
}

} // namespace percas
