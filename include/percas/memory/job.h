#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "percas/types/enum_names.h"

namespace percas {

// A job's life (docs/workers.md): queued, leased by one worker while it
// runs, then done; a job failing max-attempts times is quarantined with
// its error. An expired lease makes a leased job claimable again.
enum class JobState { kQueued, kLeased, kDone, kQuarantined };
PERCAS_ENUM_NAMES(JobState, "queued", "leased", "done", "quarantined")

// What to run: one asynchronous step of a pipeline on one stored scene
// (and, for object triggers, for one object of it).
struct JobSpec {
  std::string pipeline;  // the descriptor's name
  std::string step;      // the async step's name in it
  std::string scene_id;  // the stored scene it runs on
  std::string object_id; // the object that triggered it; empty for every_scene
  int priority = 0;      // higher runs first
  // changed_object: one job per object and scene it changed in (else one
  // per object). Only the id depends on it.
  bool per_scene = false;
};

struct Job {
  std::string id; // JobId(spec): the same job enqueued twice is one job
  JobSpec spec;
  JobState state = JobState::kQueued;
  std::string lease_owner; // the worker holding it
  std::int64_t lease_expires_ns = 0;
  std::int64_t not_before_ns = 0; // a retry's backoff
  int attempts = 0;               // claims so far (a dead worker's count)
  int failures = 0; // attempts that failed (quarantine counts these)
  std::string last_error;
  std::int64_t enqueued_ns = 0;
  std::int64_t started_ns = 0;  // the last claim
  std::int64_t finished_ns = 0; // done or quarantined
};

// A job's identity, from what it runs (24 hex digits): the pipeline, the
// step and its object (and scene, per_scene), or its scene when it has no
// object. Enqueueing is idempotent (an object's job is enqueued once,
// whichever scene first shows it), and results keyed by it are written once.
std::string JobId(const JobSpec &spec);

struct JobStats {
  std::int64_t queued = 0, leased = 0, done = 0, quarantined = 0;
  std::int64_t expired = 0; // leased, with the lease run out (a dead worker's)
  // Done jobs: from enqueueing to done, and from the last claim to done.
  std::vector<double> wait_ms, run_ms;
  std::vector<std::pair<std::string, std::int64_t>> done_by_worker;
};

// The state a stored or given name spells, or nullopt.
std::optional<JobState> JobStateNamed(std::string_view name);

} // namespace percas
