// The job queue of the embedded memory: idempotent enqueueing, claims in
// priority order that two workers never share, leases that run out,
// backoff, quarantine, and what `percas jobs` reports.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <set>
#include <thread>

#include "percas/annotator/services.h"
#include "percas/error.h"
#include "percas/memory/memory_recorder.h"
#include "percas/memory/perceptual_memory.h"
#include "percas/typesystem/object_identity.h"
#include "percas/pipeline/pipeline_loader.h"
#include "percas/registry.h"
#include "support/test_support.h"

namespace percas {
namespace {

constexpr std::int64_t kMs = 1'000'000;

// Every queue test runs on the embedded store and, when the tests have a
// MongoDB server (PERCAS_TEST_MONGODB_URI), on a database of its own there.
class JobQueue : public ::testing::TestWithParam<std::string> {
protected:
  std::string Uri(const std::string &name) const {
    if (GetParam() == "sqlite")
      return "sqlite:" + test::TempDir(name) + "/m.db";
    return test::TestDatabaseUri(name);
  }
  void SetUp() override {
    if (GetParam() == "mongodb" && test::TestDatabaseUri("probe").empty())
      GTEST_SKIP() << "no MongoDB test server (PERCAS_TEST_MONGODB_URI)";
  }
};

INSTANTIATE_TEST_SUITE_P(Stores, JobQueue,
                         ::testing::Values("sqlite", "mongodb"),
                         [](const auto &param_info) {
                           return param_info.param;
                         });

JobSpec Spec(const std::string &scene, const std::string &step = "colors",
             int priority = 0) {
  return JobSpec{"tabletop", step, scene, "", priority};
}

TEST_P(JobQueue, EnqueueingIsIdempotentAndClaimsFollowPriorityThenAge) {
  auto memory = OpenMemory(Uri("jobs_order"));
  EXPECT_TRUE(memory->EnqueueJob(Spec("s1"), 100));
  EXPECT_FALSE(memory->EnqueueJob(Spec("s1"), 200)); // the same job
  EXPECT_TRUE(memory->EnqueueJob(Spec("s2"), 300));
  EXPECT_TRUE(memory->EnqueueJob(Spec("s3", "recognition", 5), 400));
  EXPECT_TRUE(memory->EnqueueJob(JobSpec{"other", "colors", "s4", "", 9}, 500));
  // An object's job is one whatever scene shows it.
  EXPECT_EQ(JobId(JobSpec{"tabletop", "psorr", "s1", "obj-1", 0}),
            JobId(JobSpec{"tabletop", "psorr", "s2", "obj-1", 0}));
  EXPECT_NE(JobId(Spec("s1")), JobId(Spec("s2")));
  EXPECT_NE(JobId(Spec("s1")), JobId(Spec("s1", "recognition")));
  ASSERT_EQ(memory->ListJobs().size(), 4u);

  std::vector<std::string> order;
  while (auto job = memory->ClaimJob("w", {"tabletop"}, 1000 * kMs, 1000))
    order.push_back(job->spec.scene_id);
  // Priority first, then the oldest; the other pipeline's job is not ours.
  EXPECT_EQ(order, (std::vector<std::string>{"s3", "s1", "s2"}));
  EXPECT_EQ(memory->ListJobs(JobState::kQueued).size(), 1u);
  EXPECT_EQ(memory->ListJobs(JobState::kLeased).size(), 3u);
  // One job by id, as examine through the queue polls it.
  const auto s3 = memory->FindJob(JobId(Spec("s3", "recognition", 5)));
  ASSERT_TRUE(s3.has_value());
  EXPECT_EQ(s3->state, JobState::kLeased);
  EXPECT_EQ(s3->spec.scene_id, "s3");
  EXPECT_EQ(s3->lease_owner, "w");
  EXPECT_EQ(memory->FindJob(JobId(JobSpec{"other", "colors", "s4", "", 9}))->state, JobState::kQueued);
  EXPECT_FALSE(memory->FindJob(JobId(Spec("s9"))).has_value());
  // changed_object's jobs are one per object and scene.
  JobSpec changed{"tabletop", "psorr", "s1", "obj-1", 0, true};
  JobSpec again = changed;
  again.scene_id = "s2";
  EXPECT_NE(JobId(changed), JobId(again));
  EXPECT_NE(JobId(changed), JobId(JobSpec{"tabletop", "psorr", "s1", "obj-1", 0}));
}

// An idle worker's wait: on a change stream where the store has one (a
// MongoDB replica set) a job enqueued by another connection wakes it long
// before its timeout; elsewhere it polls, and says why.
TEST_P(JobQueue, AnIdleWorkerWakesOnANewJobOrSaysWhyItPolls) {
  const std::string uri = Uri("jobs_wakeup");
  auto memory = OpenMemory(uri);
  const auto wakeup = memory->WatchJobs();
  wakeup->Wait(std::chrono::milliseconds(20)); // opens the stream, if any
  const std::string mode = wakeup->Mode();
  if (GetParam() == "sqlite") {
    EXPECT_EQ(mode, "polling");
    return;
  }
  if (mode != "change stream") {
    // The MongoDB test server (CongoDB) is no replica set.
    EXPECT_EQ(mode.rfind("polling (the server has no change streams: ", 0), 0u) << mode;
    std::printf("MongoDB test server: %s\n", mode.c_str());
    return;
  }
  auto other = OpenMemory(uri);
  std::thread enqueue([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    other->EnqueueJob(Spec("s1"), SystemClockNs());
  });
  const auto start = std::chrono::steady_clock::now();
  wakeup->Wait(std::chrono::seconds(60));
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  enqueue.join();
  EXPECT_LT(waited, 30.0) << "the new job did not wake the wait";
  EXPECT_TRUE(memory->ClaimJob("w", {"tabletop"}, 1000 * kMs, SystemClockNs()).has_value());
}

TEST_P(JobQueue, AnExpiredLeaseIsClaimableAndItsOldHolderCanNoLongerFinish) {
  auto memory = OpenMemory(Uri("jobs_lease"));
  memory->EnqueueJob(Spec("s1"), 0);
  const auto a = memory->ClaimJob("a", {"tabletop"}, 100 * kMs, 1 * kMs);
  ASSERT_TRUE(a.has_value());
  EXPECT_EQ(a->attempts, 1);
  EXPECT_FALSE(memory->ClaimJob("b", {"tabletop"}, 100 * kMs, 50 * kMs)
                   .has_value()); // held
  EXPECT_TRUE(
      memory->RenewJob(a->id, "a", 100 * kMs, 60 * kMs)); // until 160 ms
  EXPECT_FALSE(
      memory->ClaimJob("b", {"tabletop"}, 100 * kMs, 150 * kMs).has_value());
  EXPECT_EQ(memory->JobsStats(200 * kMs).expired, 1);
  const auto b =
      memory->ClaimJob("b", {"tabletop"}, 100 * kMs, 200 * kMs); // a died
  ASSERT_TRUE(b.has_value());
  EXPECT_EQ(b->id, a->id);
  EXPECT_EQ(b->attempts, 2);
  EXPECT_FALSE(memory->RenewJob(a->id, "a", 100 * kMs, 210 * kMs));
  EXPECT_FALSE(memory->CompleteJob(a->id, "a", 220 * kMs));
  EXPECT_TRUE(memory->CompleteJob(b->id, "b", 230 * kMs));
  EXPECT_FALSE(memory->ClaimJob("c", {"tabletop"}, 100 * kMs, 10'000 * kMs)
                   .has_value()); // done stays done
  const JobStats stats = memory->JobsStats(300 * kMs);
  EXPECT_EQ(stats.done, 1);
  ASSERT_EQ(stats.done_by_worker.size(), 1u);
  EXPECT_EQ(stats.done_by_worker[0].first, "b");
  ASSERT_EQ(stats.run_ms.size(), 1u);
  EXPECT_DOUBLE_EQ(stats.run_ms[0], 30.0); // claimed at 200 ms, done at 230 ms
  EXPECT_DOUBLE_EQ(stats.wait_ms[0], 230.0); // enqueued at 0
}

TEST_P(JobQueue,
       FailuresBackOffThenQuarantineWithTheMessageAndRetryQueuesAgain) {
  auto memory = OpenMemory(Uri("jobs_fail"));
  memory->EnqueueJob(Spec("s1"), 0);
  std::int64_t now = 0;
  for (int failure = 1; failure <= 3; ++failure) {
    const auto job = memory->ClaimJob("w", {"tabletop"}, 1000 * kMs, now);
    ASSERT_TRUE(job.has_value()) << failure;
    EXPECT_EQ(job->failures, failure - 1);
    ASSERT_TRUE(memory->FailJob(job->id, "w", "step 'colors' failed: no points",
                                500 * kMs, 3, now));
    if (failure < 3) {
      // Backing off: not claimable before the pause is over.
      EXPECT_FALSE(
          memory->ClaimJob("w", {"tabletop"}, 1000 * kMs, now + 499 * kMs)
              .has_value());
      now += 500 * kMs;
    }
  }
  const auto quarantined = memory->ListJobs(JobState::kQuarantined);
  ASSERT_EQ(quarantined.size(), 1u);
  EXPECT_EQ(quarantined[0].last_error, "step 'colors' failed: no points");
  EXPECT_EQ(quarantined[0].failures, 3);
  EXPECT_FALSE(
      memory->ClaimJob("w", {"tabletop"}, 1000 * kMs, now + 10'000 * kMs)
          .has_value());
  EXPECT_EQ(memory->RetryQuarantinedJobs(now), 1);
  const auto again = memory->ClaimJob("w", {"tabletop"}, 1000 * kMs, now);
  ASSERT_TRUE(again.has_value());
  EXPECT_EQ(again->failures, 0);
  // Given back unfinished (a stopping worker): queued, the claim not counted.
  EXPECT_TRUE(memory->ReleaseJob(again->id, "w"));
  const auto after = memory->ClaimJob("w", {"tabletop"}, 1000 * kMs, now);
  ASSERT_TRUE(after.has_value());
  EXPECT_EQ(after->attempts, again->attempts);
  EXPECT_TRUE(memory->CompleteJob(after->id, "w", now));
  EXPECT_EQ(memory->PurgeDoneJobs(), 1);
  EXPECT_TRUE(memory->ListJobs().empty());
}

// Four threads with their own connections claim 400 jobs at once: each is
// leased to exactly one.
TEST_P(JobQueue, ConcurrentClaimsNeverShareAJob) {
  const std::string path = Uri("jobs_race");
  {
    auto memory = OpenMemory(path);
    for (int i = 0; i < 400; ++i)
      memory->EnqueueJob(Spec("s" + std::to_string(i)), i);
  }
  std::vector<std::vector<std::string>> claimed(4);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      auto memory = OpenMemory(path);
      const std::string me = "w" + std::to_string(t);
      while (auto job = memory->ClaimJob(me, {"tabletop"}, 60'000 * kMs,
                                         SystemClockNs())) {
        claimed[static_cast<std::size_t>(t)].push_back(job->id);
        EXPECT_TRUE(memory->CompleteJob(job->id, me, SystemClockNs()));
      }
    });
  }
  for (auto &th : threads)
    th.join();
  std::set<std::string> all;
  std::size_t total = 0;
  for (const auto &c : claimed) {
    total += c.size();
    all.insert(c.begin(), c.end());
  }
  EXPECT_EQ(total, 400u);
  EXPECT_EQ(all.size(), 400u);
  EXPECT_EQ(OpenMemory(path, MemoryAccess::kReadOnly)
                ->JobsStats(SystemClockNs())
                .done,
            400);
}

ObjectAttribute Value(const std::string &key, const std::string &value) {
  ObjectAttribute a;
  a.key = key;
  a.value = value;
  return a;
}

std::set<std::string> KeysValues(const StoredObject &o) {
  std::set<std::string> out;
  for (const auto &a : o.attributes)
    out.insert(a.key + "=" + a.value);
  return out;
}

// A worker's attribute (model) survives the loop's next write of the
// belief, and the worker's merge leaves the loop's pose alone.
TEST_P(JobQueue, AWorkersAttributesSurviveTheLoopsWritesAndLeaveItsPose) {
  auto memory = OpenMemory(Uri("jobs_merge"));
  StoredObject o;
  o.id = "obj-1";
  o.state = "present";
  o.pose.frame = "world";
  o.attributes = {Value("color", "red")};
  memory->PutObject(o);
  EXPECT_FALSE(
      memory->MergeObjectAttributes("obj-none", {Value("model", "mug")}));
  ASSERT_TRUE(memory->MergeObjectAttributes("obj-1", {Value("model", "mug")}));
  // The loop's next sighting: a new colour and pose, no model.
  o.attributes = {Value("color", "blue")};
  o.pose.position = Eigen::Vector3d(1, 2, 3);
  o.keep_other_attributes = true;
  memory->PutObject(o);
  auto stored = memory->FindObject("obj-1");
  ASSERT_TRUE(stored.has_value());
  EXPECT_EQ(KeysValues(*stored),
            (std::set<std::string>{"color=blue", "model=mug"}));
  EXPECT_EQ(stored->pose.position, Eigen::Vector3d(1, 2, 3));
  // The worker's merge changes attributes only.
  ASSERT_TRUE(memory->MergeObjectAttributes("obj-1", {Value("model", "cup")}));
  stored = memory->FindObject("obj-1");
  EXPECT_EQ(KeysValues(*stored),
            (std::set<std::string>{"color=blue", "model=cup"}));
  EXPECT_EQ(stored->pose.position, Eigen::Vector3d(1, 2, 3));
  // Without the flag a write replaces the attributes whole.
  o.keep_other_attributes = false;
  memory->PutObject(o);
  EXPECT_EQ(KeysValues(*memory->FindObject("obj-1")),
            std::set<std::string>{"color=blue"});
}

std::string LoadError(const std::string &yaml) {
  Registry registry;
  registry.LoadPlugins({test::BinaryDir() + "/lib/percas/plugins"});
  try {
    ParsePipeline(yaml, "async.yaml", registry);
  } catch (const ConfigError &e) {
    return e.what();
  }
  return "no error";
}

StoredObject Belief(const std::string &id, const std::string &state,
                    const std::string &color, double x) {
  StoredObject o;
  o.id = id;
  o.state = state;
  o.pose.frame = "world";
  o.pose.position = Eigen::Vector3d(x, 0.2, 0.8);
  ObjectAttribute a;
  a.key = "color";
  a.value = color;
  o.attributes.push_back(a);
  ObjectAttribute volume;  // a number: changes with every sighting, ignored
  volume.key = "volume_l";
  volume.number = x;
  o.attributes.push_back(volume);
  return o;
}

// A frame showing these identities, stamped `t` seconds.
Cas FrameShowing(const std::vector<std::string> &ids, int t) {
  Cas cas = test::MakeCas(test::MakePlaneCloud(4, 4, 1.f), static_cast<std::uint64_t>(t));
  cas.set_stamp_ns(static_cast<std::int64_t>(t) * 1'000'000'000);
  int k = 0;
  for (const auto &id : ids) {
    Hypothesis &h = cas.AddHypothesis({k++}, Roi{0, 0, 1, 1});
    ObjectIdentity identity;
    identity.object_id = id;
    cas.Annotate(h, identity);
  }
  return cas;
}

// changed_object: a job for an object on each recorded scene that shows it
// moved, with another symbolic attribute or in another state; none for a
// new object, for centimetres of pose noise or for a changed number.
TEST_P(JobQueue, ChangedObjectJobsFollowMovesAttributesAndStates) {
  auto memory = OpenMemory(Uri("changed_object"));
  StepConfig step;
  step.name = "recheck";
  step.annotator = "ColorAnnotator";
  step.async = true;
  step.trigger = AsyncTrigger::kChangedObject;
  int confirmations = 1;
  const auto run = [&](const std::vector<std::pair<std::vector<StoredObject>, std::vector<std::string>>> &frames,
                       int first_t) {
    MemoryRecorderOptions options;
    options.changed_object_confirmations = confirmations;
    options.pipeline = "tabletop";
    options.async_steps = {step};
    options.writer = DefaultWriterOptions(*memory);
    MemoryRecorder recorder(*memory, options);
    int t = first_t;
    for (const auto &[beliefs, shown] : frames) {
      for (const auto &b : beliefs) recorder.RecordObject(b);
      recorder.Record(FrameShowing(shown, t++), FrameResult{});
    }
    EXPECT_EQ(recorder.Close().failed, 0u);
  };
  run({{{Belief("obj-a", "present", "red", 0.0), Belief("obj-b", "present", "blue", 1.0)}, {"obj-a", "obj-b"}},
       {{Belief("obj-a", "present", "red", 0.01), Belief("obj-b", "present", "blue", 1.0)}, {"obj-a", "obj-b"}},
       {{Belief("obj-a", "present", "red", 0.21), Belief("obj-b", "present", "blue", 1.0)}, {"obj-a", "obj-b"}},
       {{Belief("obj-a", "present", "red", 0.21), Belief("obj-b", "present", "red", 1.0)}, {"obj-a", "obj-b"}},
       {{Belief("obj-a", "occluded", "red", 0.21), Belief("obj-b", "present", "red", 1.0)}, {"obj-b"}},
       {{Belief("obj-a", "present", "red", 0.21), Belief("obj-b", "present", "red", 1.0)}, {"obj-a", "obj-b"}}},
      1);
  // A later run compares its first sighting with what the memory holds.
  run({{{Belief("obj-a", "present", "red", 0.22), Belief("obj-b", "present", "red", 1.5)}, {"obj-a", "obj-b"}}}, 7);

  const auto scenes = memory->ListScenes();
  ASSERT_EQ(scenes.size(), 7u);
  std::set<std::pair<std::string, std::string>> expected{{"obj-a", scenes[2].id},  // moved 20 cm
                                                         {"obj-b", scenes[3].id},  // blue -> red
                                                         {"obj-a", scenes[5].id},  // occluded -> present
                                                         {"obj-b", scenes[6].id}}; // moved since the last run
  std::set<std::pair<std::string, std::string>> queued;
  for (const auto &job : memory->ListJobs()) {
    EXPECT_EQ(job.spec.step, "recheck");
    queued.insert({job.spec.object_id, job.spec.scene_id});
  }
  EXPECT_EQ(queued, expected);

  // By default a change must hold for two beliefs in a row: a one-sighting
  // flicker makes no job, a change that stays makes one, on the second.
  confirmations = 2;
  memory->PurgeDoneJobs();
  const std::size_t before = memory->ListJobs().size();
  run({{{Belief("obj-b", "present", "green", 1.5)}, {"obj-b"}},   // 8: flicker
       {{Belief("obj-b", "present", "red", 1.5)}, {"obj-b"}},     // 9: back
       {{Belief("obj-b", "present", "green", 1.5)}, {"obj-b"}},   // 10: green...
       {{Belief("obj-b", "present", "green", 1.51)}, {"obj-b"}}}, // 11: ...holds
      8);
  const auto later = memory->ListScenes();
  ASSERT_EQ(later.size(), 11u);
  std::vector<std::string> flicker_jobs;
  for (const auto &job : memory->ListJobs()) {
    if (!expected.count({job.spec.object_id, job.spec.scene_id})) flicker_jobs.push_back(job.spec.scene_id);
  }
  EXPECT_EQ(memory->ListJobs().size(), before + 1);
  EXPECT_EQ(flicker_jobs, std::vector<std::string>{later[10].id});
}

TEST(AsyncSteps, AreValidatedAgainstWhatTheMemoryStores) {
  const std::string base =
      "name: a\nsource: {type: pcd}\nsteps:\n  - {annotator: NormalEstimator}\n"
      "  - {annotator: PlaneAnnotator}\n  - {annotator: ClusterExtractor}\n";
  EXPECT_EQ(LoadError(base + "  - {annotator: ColorAnnotator, async: true, "
                             "trigger: new_object, priority: 3}\n"),
            "no error");
  EXPECT_EQ(LoadError(base + "  - {annotator: ColorAnnotator, async: true, trigger: changed_object}\n"),
            "no error");
  // PSORR reads normals, which the memory keeps only when asked to.
  const std::string psorr =
      "  - {annotator: PsorrAnnotator, async: true, params: {library: x}}\n";
  EXPECT_NE(LoadError(base + psorr)
                .find("is asynchronous and reads the view 'normals', which the "
                      "memory does not "
                      "store (keep it with memory: {store: [normals]})"),
            std::string::npos)
      << LoadError(base + psorr);
  EXPECT_EQ(LoadError("memory: {uri: \"sqlite:m.db\", store: [normals]}\n" +
                      base + psorr),
            "no error");
  EXPECT_NE(
      LoadError(base + "  - {annotator: ColorAnnotator, trigger: new_object}\n")
          .find("trigger: only an asynchronous step (async: true) has one"),
      std::string::npos);
  EXPECT_NE(
      LoadError(
          base +
          "  - {annotator: ColorAnnotator, async: true, trigger: sometimes}\n")
          .find("'sometimes' is not one of every_scene, new_object, changed_object"),
      std::string::npos);
  // A live step cannot read what an asynchronous one writes.
  EXPECT_NE(LoadError(base +
                      "  - {annotator: PrimitiveShapeAnnotator, async: true}\n"
                      "  - {annotator: ShapeAnnotator}\n")
                .find("ShapeAnnotator"),
            std::string::npos);
}

} // namespace
} // namespace percas
