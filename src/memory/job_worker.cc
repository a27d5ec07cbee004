#include "percas/memory/job_worker.h"

#include <bson/bson.h>
#include <unistd.h>

#include <algorithm>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "percas/annotator/services.h"
#include "percas/engine.h"
#include "percas/error.h"
#include "percas/memory/perceptual_memory.h"
#include "percas/registry.h"
#include "percas/typesystem/object_identity.h"

namespace percas {
namespace {

std::string DefaultName() {
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0)
    std::snprintf(host, sizeof host, "localhost");
  return std::string(host) + ":" + std::to_string(getpid());
}

// The _id of a stored layer document ("" when it has none).
std::string LayerId(const std::vector<std::uint8_t> &doc) {
  bson_t b;
  if (!bson_init_static(&b, doc.data(), doc.size()))
    return "";
  bson_iter_t it;
  if (!bson_iter_init_find(&it, &b, "_id") || !BSON_ITER_HOLDS_OID(&it))
    return "";
  char hex[25];
  bson_oid_to_string(bson_iter_oid(&it), hex);
  return hex;
}

// Renews a job's lease at a third of its length while the job runs.
class LeaseKeeper {
public:
  LeaseKeeper(PerceptualMemory &memory, const Job &job,
              const std::string &worker, std::chrono::milliseconds lease)
      : thread_([this, &memory, id = job.id, worker, lease] {
          std::unique_lock lock(mutex_);
          while (!done_) {
            if (changed_.wait_for(lock, lease / 3, [&] { return done_; }))
              break;
            lock.unlock();
            bool held = false;
            try {
              held = memory.RenewJob(id, worker,
                                     std::chrono::nanoseconds(lease).count(),
                                     SystemClockNs());
            } catch (const Error &) {
              held = true; // the store is away: the lease may still hold;
                           // completing will tell
            }
            lock.lock();
            if (!held)
              lost_ = true;
          }
        }) {}
  ~LeaseKeeper() {
    {
      std::lock_guard lock(mutex_);
      done_ = true;
    }
    changed_.notify_all();
    thread_.join();
  }
  bool lost() {
    std::lock_guard lock(mutex_);
    return lost_;
  }

private:
  std::mutex mutex_;
  std::condition_variable changed_;
  bool done_ = false;
  bool lost_ = false;
  std::thread thread_;
};

// One worker thread: its engines (one per step, opened once) and its loop.
class WorkerThread {
public:
  WorkerThread(PerceptualMemory &memory, const Registry &registry,
               const PipelineConfig &config, const WorkerOptions &options,
               std::string name)
      : memory_(memory), registry_(registry), config_(config),
        options_(options), name_(std::move(name)) {}

  void Run(WorkerSummary &summary, std::mutex &summary_mutex) {
    const std::vector<std::string> pipelines = {config_.name};
    const std::unique_ptr<JobWakeup> wakeup = memory_.WatchJobs();
    std::string mode = wakeup->Mode();
    for (;;) {
      if (options_.stop && options_.stop->load())
        return;
      std::optional<Job> job;
      try {
        job = memory_.ClaimJob(name_, pipelines,
                               std::chrono::nanoseconds(options_.lease).count(),
                               SystemClockNs());
      } catch (const IoError &e) {
        Report(std::string("claiming: ") + e.what() + " (retrying)");
      }
      if (!job) {
        bool pending = true;
        if (options_.until_idle)
          WhileUnreachable("listing jobs", [&] { pending = Pending(); });
        if (options_.until_idle && !pending)
          return;
        wakeup->Wait(options_.poll);
        if (wakeup->Mode() != mode) {
          mode = wakeup->Mode();
          Report("waits for jobs by " + mode);
        }
        continue;
      }
      const Outcome outcome = RunOne(*job);
      std::lock_guard lock(summary_mutex);
      summary.done += outcome == Outcome::kDone;
      summary.failed +=
          outcome == Outcome::kFailed || outcome == Outcome::kQuarantined;
      summary.quarantined += outcome == Outcome::kQuarantined;
      summary.lost += outcome == Outcome::kLost;
    }
  }

private:
  enum class Outcome { kDone, kFailed, kQuarantined, kLost };

  void Report(const std::string &message) const {
    if (options_.report)
      options_.report(name_ + ": " + message);
  }

  // Jobs of the pipeline not yet done or quarantined: an idle worker with
  // --until-idle waits for them (a backoff, another worker's lease).
  bool Pending() const {
    for (const JobState s : {JobState::kQueued, JobState::kLeased}) {
      for (const Job &j : memory_.ListJobs(s)) {
        if (j.spec.pipeline == config_.name)
          return true;
      }
    }
    return false;
  }

  Engine &EngineFor(const StepConfig &step) {
    auto it = engines_.find(step.name);
    if (it != engines_.end())
      return *it->second;
    PipelineConfig single;
    single.file = config_.file;
    single.name = config_.name;
    single.source.type = SourceKind::kMemory;
    StepConfig live = step;
    live.async = false;
    single.steps = {live};
    Services services;
    services.memory = &memory_;
    return *engines_
                .emplace(step.name,
                         std::make_unique<Engine>(single, registry_, services))
                .first->second;
  }

  // An object's job annotates that object alone: the scene's other
  // hypotheses are its other objects' jobs (each would otherwise store the
  // step's annotations of every hypothesis again in its own layer).
  static void KeepOnlyObject(Cas &cas, const std::string &object_id) {
    auto &hypotheses = cas.hypotheses();
    const std::size_t stored = cas.origin() ? cas.origin()->hypotheses : 0;
    std::size_t kept_stored = 0, index = 0;
    for (auto it = hypotheses.begin(); it != hypotheses.end(); ++index) {
      bool is_object = false;
      for (const auto *identity : it->Select<ObjectIdentity>())
        is_object |= identity->object_id == object_id;
      if (is_object) {
        kept_stored += index < stored;
        ++it;
      } else {
        it = hypotheses.erase(it);
      }
    }
    if (cas.origin()) {
      Cas::StoredOrigin origin = *cas.origin();
      origin.hypotheses = kept_stored;
      cas.set_origin(std::move(origin));
    }
  }

  // Runs the job; throws Error with what failed.
  void Execute(const Job &job) {
    const auto step = std::find_if(config_.steps.begin(), config_.steps.end(),
                                   [&](const StepConfig &s) {
                                     return s.name == job.spec.step && s.async;
                                   });
    if (step == config_.steps.end()) {
      throw ConfigError("pipeline " + config_.name +
                        " has no asynchronous step '" + job.spec.step + "'");
    }
    DecodedScene scene = LoadScene(memory_, job.spec.scene_id, registry_);
    if (!job.spec.object_id.empty())
      KeepOnlyObject(scene.cas, job.spec.object_id);
    bool stored = false;
    for (const auto &layer : memory_.LoadSceneLayers(job.spec.scene_id))
      stored |= LayerId(layer) == job.id;
    if (!stored) {
      // An attempt that stored its layer and died before completing left
      // the results: running the step again would add them twice.
      const FrameResult result = EngineFor(*step).Process(scene.cas);
      if (!result.failures.empty())
        throw Error(result.failures.front().message);
      SceneInfo info;
      info.id = job.id; // the layer's id: the job's, so that it is stored once
      info.pipeline = config_.name;
      info.pipeline_file = config_.file;
      info.timings = result.timings;
      memory_.StoreSceneLayer(scene.cas, info);
    }
    // The beliefs of the objects it annotated (an object's job: that
    // object, KeepOnlyObject) gain the step's attributes.
    std::vector<AttributeSource> sources;
    for (const auto &a : registry_.GetAnnotator(step->annotator)
                             .description.contract.attributes) {
      sources.push_back(ParseAttributeSource(a.key, a.feature, a.numeric));
    }
    if (sources.empty())
      return;
    for (const Hypothesis &h : scene.cas.hypotheses()) {
      for (const auto *identity : h.Select<ObjectIdentity>()) {
        const auto found = AttributesOf(scene.cas, h, sources);
        if (found.empty())
          continue;
        // Only the attributes: the loop may have written its pose and
        // state meanwhile. No belief yet (queued behind the scene in the
        // live run): retried.
        if (!memory_.MergeObjectAttributes(identity->object_id, found))
          throw Error("object " + identity->object_id +
                      " is not in memory yet");
      }
    }
  }

  // `f` again while the store cannot be reached (an IoError), pausing
  // between tries; false when the worker is told to stop first.
  template <class F> bool WhileUnreachable(const std::string &what, F f) {
    for (bool reported = false;;) {
      try {
        f();
        return true;
      } catch (const IoError &e) {
        if (!reported)
          Report(what + ": " + e.what() + " (retrying)");
        reported = true;
      }
      if (options_.stop && options_.stop->load())
        return false;
      std::this_thread::sleep_for(options_.poll);
    }
  }

  Outcome RunOne(const Job &job) {
    std::string error;
    bool lost = false, unreachable = false;
    {
      LeaseKeeper lease(memory_, job, name_, options_.lease);
      try {
        Execute(job);
      } catch (const IoError &e) {
        // The store, not the step: no failure counted. The job is left to
        // its lease (a layer it stored makes the next run only complete it).
        Report("job " + job.id + ": " + e.what() +
               " (the store is unreachable; the job is retried)");
        unreachable = true;
      } catch (const std::exception
                   &e) { // a plugin's exception stops here, not the worker
        error = e.what();
      }
      lost = lease.lost();
    }
    if (unreachable) {
      std::this_thread::sleep_for(options_.poll);
      return Outcome::kLost;
    }
    const std::int64_t now = SystemClockNs();
    if (error.empty()) {
      bool completed = false;
      if (!WhileUnreachable("completing job " + job.id, [&] {
            completed = memory_.CompleteJob(job.id, name_, now);
          }))
        return Outcome::kLost;
      if (completed)
        return Outcome::kDone;
      Report("job " + job.id +
             ": the lease ran out before it was done (another worker has it)");
      return Outcome::kLost;
    }
    if (lost)
      return Outcome::kLost;
    const auto backoff =
        options_.retry_after * (1LL << std::min(job.failures, 16));
    const bool quarantined = job.failures + 1 >= options_.max_failures;
    WhileUnreachable("recording a failure of job " + job.id, [&] {
      memory_.FailJob(job.id, name_, error,
                      std::chrono::nanoseconds(backoff).count(),
                      options_.max_failures, now);
    });
    Report("job " + job.id + " (" + job.spec.step + " on scene " +
           job.spec.scene_id + ") failed: " + error +
           (quarantined ? " (quarantined)" : " (retried)"));
    return quarantined ? Outcome::kQuarantined : Outcome::kFailed;
  }

  PerceptualMemory &memory_;
  const Registry &registry_;
  const PipelineConfig &config_;
  const WorkerOptions &options_;
  std::string name_;
  std::map<std::string, std::unique_ptr<Engine>> engines_;
};

} // namespace

WorkerSummary RunWorker(PerceptualMemory &memory, const Registry &registry,
                        const PipelineConfig &config,
                        const WorkerOptions &options) {
  if (std::none_of(config.steps.begin(), config.steps.end(),
                   [](const StepConfig &s) { return s.async; })) {
    throw ConfigError(config.file + ": pipeline " + config.name +
                      " has no asynchronous step (async: true)");
  }
  memory.ListJobs(JobState::kQueued); // a store without a queue says so now
  const std::string name = options.name.empty() ? DefaultName() : options.name;
  WorkerSummary summary;
  std::mutex summary_mutex;
  std::vector<std::unique_ptr<WorkerThread>> workers;
  const int n = std::max(1, options.concurrency);
  for (int k = 0; k < n; ++k) {
    workers.push_back(std::make_unique<WorkerThread>(
        memory, registry, config, options,
        n == 1 ? name : name + "/" + std::to_string(k)));
  }
  std::vector<std::thread> threads;
  std::string fatal;
  for (auto &w : workers) {
    threads.emplace_back([&, worker = w.get()] {
      try {
        worker->Run(summary, summary_mutex);
      } catch (const std::exception &e) { // the store failed for good: this
                                          // thread stops, the others go on
        std::lock_guard lock(summary_mutex);
        if (fatal.empty())
          fatal = e.what();
      }
    });
  }
  for (auto &t : threads)
    t.join();
  if (!fatal.empty())
    throw IoError(memory.uri() + ": the worker stopped: " + fatal);
  return summary;
}

} // namespace percas
