// `percas worker` as users run it: worker processes draining a memory's
// jobs while some are killed with SIGKILL, a failing step quarantined, and
// a frame loop whose asynchronous step's results reach the beliefs later.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "percas/memory/perceptual_memory.h"
#include "percas/registry.h"
#include "percas/typesystem/color_labels.h"
#include "percas/typesystem/object_identity.h"
#include "support/test_support.h"

extern char **environ;

namespace percas {
namespace {

using json = nlohmann::json;

// A `percas` process running in the background.
pid_t Spawn(const std::vector<std::string> &args) {
  std::vector<std::string> all = {test::BinaryDir() + "/bin/percas"};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char *> argv;
  for (auto &a : all)
    argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  EXPECT_EQ(posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ),
            0);
  return pid;
}

int Wait(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
}

std::string LayerIds(const PerceptualMemory &memory, const std::string &scene,
                     std::size_t *count) {
  std::set<std::string> ids;
  const auto layers = memory.LoadSceneLayers(scene);
  *count = layers.size();
  // The worker keys each layer by its job: JobId of (pipeline, step, scene).
  for (const auto &job : memory.ListJobs()) {
    if (job.spec.scene_id == scene)
      ids.insert(job.id);
  }
  std::string out;
  for (const auto &id : ids)
    out += id + " ";
  return out;
}

const char *kSegmentation = "source: {type: pcd}\nsteps:\n  - {annotator: "
                            "NormalEstimator, name: normals}\n"
                            "  - {annotator: PlaneAnnotator, name: planes}\n  "
                            "- {annotator: ClusterExtractor, name: clusters}\n";

// Segmentation, then ten asynchronous colour steps: ten jobs per scene.
std::string TenAsyncColourSteps(const std::string &name) {
  std::ostringstream pipeline;
  pipeline << "name: " << name << "\n" << kSegmentation;
  for (int k = 0; k < 10; ++k)
    pipeline << "  - {annotator: ColorAnnotator, name: colors_" << k
             << ", async: true}\n";
  return pipeline.str();
}

// On the embedded store and, when the tests have one, the MongoDB server.
class WorkerStores : public ::testing::TestWithParam<std::string> {
protected:
  void SetUp() override {
    if (GetParam() == "mongodb" && test::TestDatabaseUri("probe").empty())
      GTEST_SKIP() << "no MongoDB test server (PERCAS_TEST_MONGODB_URI)";
  }
};

INSTANTIATE_TEST_SUITE_P(Stores, WorkerStores,
                         ::testing::Values("sqlite", "mongodb"),
                         [](const auto &param_info) {
                           return param_info.param;
                         });

TEST_P(WorkerStores, WorkersKilledMidRunLoseNothingAndStoreEachResultOnce) {
  const std::string dir = test::TempDir("worker_kill_" + GetParam());
  auto r = test::RunTool("percas",
                         {"synth", "--out", dir + "/frames", "--frames", "100",
                          "--width", "160", "--height", "120", "--seed", "3",
                          "--min-objects", "2", "--max-objects", "3"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ofstream(dir + "/ten.yaml") << TenAsyncColourSteps("ten_async");
  const std::string memory_path = GetParam() == "sqlite"
                                      ? dir + "/memory.db"
                                      : test::TestDatabaseUri("worker_kill");
  r = test::RunTool("percas",
                    {"run", dir + "/ten.yaml", "--input", dir + "/frames/pcd",
                     "--memory", memory_path, "-q", "-o", dir + "/out.jsonl"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_EQ(OpenMemory(memory_path, MemoryAccess::kReadOnly)
                ->JobsStats(SystemClockNs())
                .queued,
            1000);

  const std::vector<std::string> worker = {
      "worker",       memory_path, "-p", dir + "/ten.yaml",
      "--until-idle", "--lease",   "1",  "--poll-ms",
      "20",           "-q"};
  std::vector<pid_t> running;
  for (int k = 0; k < 3; ++k)
    running.push_back(Spawn(worker));
  // Two of them killed while they hold jobs, and replaced.
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  kill(running[0], SIGKILL);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  kill(running[1], SIGKILL);
  EXPECT_EQ(Wait(running[0]), -SIGKILL);
  EXPECT_EQ(Wait(running[1]), -SIGKILL);
  running.erase(running.begin(), running.begin() + 2);
  for (int k = 0; k < 2; ++k)
    running.push_back(Spawn(worker));
  for (pid_t pid : running)
    EXPECT_EQ(Wait(pid), 0);

  const auto memory = OpenMemory(memory_path, MemoryAccess::kReadOnly);
  const JobStats stats = memory->JobsStats(SystemClockNs());
  EXPECT_EQ(stats.done, 1000);
  EXPECT_EQ(stats.queued + stats.leased + stats.quarantined, 0);
  std::printf("1000 jobs by %zu workers (two killed): done per worker",
              stats.done_by_worker.size());
  for (const auto &[name, n] : stats.done_by_worker)
    std::printf(" %lld", static_cast<long long>(n));
  std::printf("\n");
  // Every scene has one layer per job, each stored once.
  int scenes = 0;
  for (const auto &scene : memory->ListScenes()) {
    std::size_t layers = 0;
    const std::string jobs = LayerIds(*memory, scene.id, &layers);
    EXPECT_EQ(layers, 10u) << scene.id << ": " << jobs;
    ++scenes;
  }
  EXPECT_EQ(scenes, 100);
}

TEST(WorkerCli,
     AFailingStepIsRetriedThenQuarantinedWithItsErrorAndTheWorkerGoesOn) {
  const std::string dir = test::TempDir("worker_fail");
  auto r = test::RunTool("percas",
                         {"synth", "--out", dir + "/frames", "--frames", "3",
                          "--width", "160", "--height", "120", "--seed", "4"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ofstream(dir + "/failing.yaml")
      << "name: failing\nmemory: {uri: \"sqlite:" << dir
      << "/memory.db\", store: [normals]}\n"
      << kSegmentation
      << "  - {annotator: ColorAnnotator, name: colors, async: true}\n"
         "  - {annotator: PsorrAnnotator, name: psorr, async: true, priority: "
         "1,\n"
         "     params: {library: /nonexistent/models.psorr}}\n";
  r = test::RunTool("percas",
                    {"run", dir + "/failing.yaml", "--input",
                     dir + "/frames/pcd", "-q", "-o", dir + "/out.jsonl"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::RunTool("percas",
                    {"worker", dir + "/memory.db", "-p", dir + "/failing.yaml",
                     "--until-idle", "--max-failures", "2", "--poll-ms", "20"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("failed: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("3 jobs done, 6 failed (3 quarantined)"),
            std::string::npos)
      << r.err;
  r = test::RunTool(
      "percas", {"jobs", "ls", dir + "/memory.db", "--state", "quarantined"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::istringstream lines(r.out);
  std::string line;
  int quarantined = 0;
  while (std::getline(lines, line)) {
    const json j = json::parse(line);
    ++quarantined;
    EXPECT_EQ(j["step"], "psorr");
    EXPECT_EQ(j["failures"], 2);
    EXPECT_NE(j["error"].get<std::string>().find("/nonexistent/models.psorr"),
              std::string::npos)
        << line;
  }
  EXPECT_EQ(quarantined, 3);
  r = test::RunTool("percas", {"jobs", "stats", dir + "/memory.db"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json::parse(r.out)["done"], 3);
  // Queued again on request (the library fixed, say).
  r = test::RunTool("percas", {"jobs", "retry", dir + "/memory.db"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(
      json::parse(test::RunTool("percas", {"jobs", "stats", dir + "/memory.db"})
                      .out)["queued"],
      3);
}

TEST(WorkerCli, SigtermFinishesTheJobsInHandAndClaimsNoMore) {
  const std::string dir = test::TempDir("worker_term");
  auto r = test::RunTool("percas",
                         {"synth", "--out", dir + "/frames", "--frames", "20",
                          "--width", "160", "--height", "120", "--seed", "5"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ofstream(dir + "/many.yaml") << TenAsyncColourSteps("many");
  r = test::RunTool("percas",
                    {"run", dir + "/many.yaml", "--input", dir + "/frames/pcd",
                     "--memory", dir + "/memory.db", "-q", "-o",
                     dir + "/out.jsonl"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // Without --until-idle a worker waits for jobs for ever; SIGTERM ends it.
  const pid_t pid = Spawn({"worker", dir + "/memory.db", "-p",
                           dir + "/many.yaml", "-j", "2", "-q"});
  // Once it is working (a signal while it loads its plugins just ends it).
  const auto memory = OpenMemory(dir + "/memory.db", MemoryAccess::kReadOnly);
  for (int k = 0; k < 500 && memory->JobsStats(SystemClockNs()).done == 0;
       ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  kill(pid, SIGTERM);
  EXPECT_EQ(Wait(pid), 0);
  const JobStats stats = memory->JobsStats(SystemClockNs());
  EXPECT_EQ(stats.leased, 0); // nothing left held
  EXPECT_GT(stats.done, 0);
  EXPECT_EQ(stats.done + stats.queued, 200);
  std::printf("stopped after %lld of 200 jobs\n",
              static_cast<long long>(stats.done));
}

// A MongoDB server of this test's own (scripts/test-mongodb.sh), frozen
// with SIGSTOP while workers drain its queue, then thawed: they wait
// through the outage (the driver's timeouts end in errors they retry) and
// finish every job once, none quarantined. Its own server, because the
// other tests share theirs.
TEST(WorkerCli, WorkersWaitOutAFrozenMongoDbServerAndLoseNothing) {
  if (test::TestDatabaseUri("probe").empty())
    GTEST_SKIP() << "no MongoDB test server (PERCAS_TEST_MONGODB_URI)";
  const std::string dir = test::TempDir("worker_frozen");
  const std::string port = std::to_string(20000 + getpid() % 20000);
  const std::string script = test::SourceDir() + "/scripts/test-mongodb.sh";
  FILE *started =
      popen((script + " start " + port + " " + dir + "/server").c_str(), "r");
  ASSERT_NE(started, nullptr);
  char line[256] = {};
  const bool got = std::fgets(line, sizeof line, started) != nullptr;
  pclose(started);
  ASSERT_TRUE(got) << "the private server did not start";
  std::string uri = line;
  uri.erase(uri.find_last_not_of(" \n") + 1);
  uri = uri.substr(0, uri.rfind('/')) + "/percas_frozen";
  struct Stop {
    std::string command;
    ~Stop() { (void)std::system(command.c_str()); }
  } stop{script + " stop " + dir + "/server"};
  const pid_t server = static_cast<pid_t>(
      std::stol(test::ReadTextFile(dir + "/server/congodb.pid")));

  auto r = test::RunTool("percas",
                         {"synth", "--out", dir + "/frames", "--frames", "20",
                          "--width", "160", "--height", "120", "--seed", "6"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ofstream(dir + "/frozen.yaml") << TenAsyncColourSteps("frozen");
  r = test::RunTool("percas", {"run", dir + "/frozen.yaml", "--input",
                               dir + "/frames/pcd", "--memory", uri, "-q", "-o",
                               dir + "/out.jsonl"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::vector<pid_t> workers;
  for (int k = 0; k < 2; ++k)
    workers.push_back(
        Spawn({"worker", uri, "-p", dir + "/frozen.yaml", "--until-idle",
               "--lease", "60", "--poll-ms", "100", "-q"}));
  // Frozen once both workers are at work: a worker that only starts during
  // the freeze cannot open the memory, and says so (exit 1), which is
  // another case than waiting it out.
  std::int64_t done_before = 0;
  std::size_t working = 0;
  {
    const auto memory = OpenMemory(uri, MemoryAccess::kReadOnly);
    for (int k = 0; k < 2000 && (done_before < 20 || working < 2); ++k) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      const JobStats before = memory->JobsStats(SystemClockNs());
      done_before = before.done;
      working = before.done_by_worker.size();
    }
  }
  EXPECT_EQ(working, 2u) << "a worker had done no job before the freeze";
  // Longer than the driver's 10 s socket timeout: requests in flight fail.
  kill(server, SIGSTOP);
  EXPECT_LT(done_before, 200) << "the queue was drained before the freeze";
  std::printf("frozen after %lld of 200 jobs\n",
              static_cast<long long>(done_before));
  std::this_thread::sleep_for(std::chrono::seconds(12));
  kill(server, SIGCONT);
  for (pid_t pid : workers)
    EXPECT_EQ(Wait(pid), 0);
  const auto memory = OpenMemory(uri, MemoryAccess::kReadOnly);
  const JobStats stats = memory->JobsStats(SystemClockNs());
  EXPECT_EQ(stats.done, 200);
  EXPECT_EQ(stats.quarantined, 0);
  for (const auto &scene : memory->ListScenes()) {
    std::size_t layers = 0;
    LayerIds(*memory, scene.id, &layers);
    EXPECT_EQ(layers, 10u) << scene.id;
  }
}

// The tabletop pipeline with its colour step made asynchronous, per new
// object: the frame loop's figures are those of the pipeline without it,
// and a worker then gives every remembered object its colour.
TEST(WorkerCli,
     AnAsynchronousStepLeavesTheFrameLoopAloneAndItsResultsReachTheBeliefs) {
  const std::string dir = test::TempDir("worker_async");
  auto r =
      test::RunTool("percas", {"synth", "--sequence", "--out", dir + "/seq",
                               "--frames", "8", "--event-every", "2", "--width",
                               "320", "--height", "240", "--seed", "13",
                               "--min-objects", "3"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ofstream(dir + "/async.yaml")
      << "extends: tabletop\nname: tabletop_async\nsteps:\n  - name: color\n"
         "    async: true\n    trigger: new_object\n";
  std::ofstream(dir + "/without.yaml")
      << "extends: tabletop\nname: without\nsteps:\n  - name: color\n"
         "    remove: true\n";
  r = test::RunTool("percas", {"run", dir + "/async.yaml", "--input",
                               dir + "/seq/pcd", "--memory", dir + "/memory.db",
                               "-q", "-o", dir + "/async.jsonl"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::RunTool("percas",
                    {"run", dir + "/without.yaml", "--input", dir + "/seq/pcd",
                     "-q", "-o", dir + "/without.jsonl"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // Per frame: the same objects at the same places.
  std::istringstream a(test::ReadTextFile(dir + "/async.jsonl")),
      b(test::ReadTextFile(dir + "/without.jsonl"));
  std::string la, lb;
  int frames = 0;
  while (std::getline(a, la) && std::getline(b, lb)) {
    const json fa = json::parse(la), fb = json::parse(lb);
    ASSERT_EQ(fa["objects"].size(), fb["objects"].size()) << "frame " << frames;
    for (std::size_t k = 0; k < fa["objects"].size(); ++k) {
      EXPECT_EQ(fa["objects"][k]["points"], fb["objects"][k]["points"])
          << "frame " << frames;
      EXPECT_EQ(fa["objects"][k]["pose"], fb["objects"][k]["pose"])
          << "frame " << frames;
      EXPECT_FALSE(fa["objects"][k].contains("color"))
          << "the colour step ran in the loop";
    }
    ++frames;
  }
  EXPECT_EQ(frames, 8);
  const auto before =
      json::parse(test::RunTool("percas", {"query", dir + "/memory.db",
                                           R"({"detect": {"state": "any"}})"})
                      .out);
  ASSERT_GE(before["objects"].size(), 3u);
  for (const auto &o : before["objects"])
    EXPECT_FALSE(o.contains("color")) << o.dump();
  const auto jobs = json::parse(
      test::RunTool("percas", {"jobs", "stats", dir + "/memory.db"}).out);
  EXPECT_EQ(jobs["queued"], before["objects"].size()); // one per object

  r = test::RunTool("percas", {"worker", dir + "/memory.db", "-p",
                               dir + "/async.yaml", "--until-idle", "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto after =
      json::parse(test::RunTool("percas", {"query", dir + "/memory.db",
                                           R"({"detect": {"state": "any"}})"})
                      .out);
  int coloured = 0;
  for (const auto &o : after["objects"])
    coloured += o.contains("color");
  std::printf("%d of %zu remembered objects coloured by the worker\n", coloured,
              after["objects"].size());
  EXPECT_GE(coloured, static_cast<int>(after["objects"].size()) - 1);

  // Each object's job annotated its own object in the scene it was first
  // seen in, and no other: a scene showing several new objects holds one
  // colour per object, not one per object and job.
  const auto memory = OpenMemory(dir + "/memory.db");
  const Registry registry;
  std::map<std::string, std::set<std::string>> objects_of_scene;
  for (const auto &job : memory->ListJobs())
    objects_of_scene[job.spec.scene_id].insert(job.spec.object_id);
  std::size_t scenes_with_several = 0;
  for (const auto &[scene_id, objects] : objects_of_scene) {
    scenes_with_several += objects.size() > 1;
    const DecodedScene scene = LoadScene(*memory, scene_id, registry);
    std::size_t coloured_hypotheses = 0;
    for (const auto &h : scene.cas.hypotheses()) {
      const auto colours = h.Select<ColorLabels>();
      ASSERT_LE(colours.size(), 1u) << "scene " << scene_id << ", hypothesis " << h.id();
      if (colours.empty())
        continue;
      ++coloured_hypotheses;
      const auto identities = h.Select<ObjectIdentity>();
      ASSERT_EQ(identities.size(), 1u);
      EXPECT_TRUE(objects.count(identities.front()->object_id))
          << "a hypothesis of an object without a job in scene " << scene_id;
    }
    EXPECT_EQ(coloured_hypotheses, objects.size()) << "scene " << scene_id;
  }
  EXPECT_GE(scenes_with_several, 1u) << "no scene shows several new objects: the check above proves nothing";
}

// examine through the queue: enqueued at high priority for the workers of
// an asynchronous pipeline, waited for; pending while no worker runs, done
// with the attribute once one does.
TEST(WorkerCli, ExamineThroughTheQueueWaitsForAWorkersResult) {
  const std::string dir = test::TempDir("worker_examine");
  auto r = test::RunTool("percas", {"synth", "--sequence", "--out", dir + "/seq", "--frames", "4", "--width", "320",
                                    "--height", "240", "--seed", "21"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ofstream(dir + "/without.yaml") << "extends: tabletop\nname: without\nsteps:\n  - name: color\n    remove: true\n";
  std::ofstream(dir + "/async.yaml")
      << "extends: tabletop\nname: tabletop_async\nsteps:\n  - name: color\n    async: true\n    trigger: new_object\n";
  const std::string memory = dir + "/memory.db";
  r = test::RunTool("percas", {"run", dir + "/without.yaml", "-i", dir + "/seq/pcd", "--memory", memory, "-q", "-o",
                               dir + "/frames.jsonl"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto objects = json::parse(test::RunTool("percas", {"query", memory, R"({"detect": {"state": "present"}})"}).out);
  ASSERT_FALSE(objects["objects"].empty());
  const std::string id = objects["objects"][0]["identity"];
  ASSERT_FALSE(objects["objects"][0].contains("color"));
  const auto examine = [&](double wait_s) {
    return R"({"examine": {"object": ")" + id + R"(", "attributes": ["color"], "queue": {"wait_s": )" +
           std::to_string(wait_s) + "}}}";
  };

  // No worker: pending, the job queued at the examine priority.
  r = test::RunTool("percas", {"query", memory, examine(0.3), "-p", dir + "/async.yaml"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json pending = json::parse(r.out);
  EXPECT_EQ(pending["status"], "pending");
  ASSERT_EQ(pending["jobs"].size(), 1u);
  EXPECT_EQ(pending["jobs"][0]["state"], "queued");
  EXPECT_EQ(pending["jobs"][0]["step"], "color");
  EXPECT_FALSE(pending["objects"][0].contains("color"));
  const auto queued = json::parse(test::RunTool("percas", {"jobs", "stats", memory}).out);
  EXPECT_EQ(queued["queued"], 1);

  // A worker of that pipeline runs it; asking again waits for the same job.
  const pid_t worker = Spawn({"worker", memory, "-p", dir + "/async.yaml", "--poll-ms", "50", "-q"});
  r = test::RunTool("percas", {"query", memory, examine(60), "-p", dir + "/async.yaml"});
  kill(worker, SIGTERM);
  EXPECT_EQ(Wait(worker), 0);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json done = json::parse(r.out);
  EXPECT_EQ(done["status"], "done") << r.out;
  EXPECT_EQ(done["jobs"][0]["id"], pending["jobs"][0]["id"]);
  ASSERT_TRUE(done["found"].contains("color")) << r.out;
  EXPECT_EQ(done["objects"][0]["color"], done["found"]["color"]);
  // ... and the belief keeps it: detect finds the object by that colour.
  const std::string colour = done["found"]["color"][0];
  const auto by_colour = json::parse(
      test::RunTool("percas", {"query", memory, R"({"detect": {"color": ")" + colour + R"("}})"}).out);
  bool found = false;
  for (const auto &o : by_colour["objects"]) found |= o["identity"] == id;
  EXPECT_TRUE(found);

  // An asynchronous step's jobs need a memory to go to.
  r = test::RunTool("percas", {"run", dir + "/async.yaml", "-i", dir + "/seq/pcd", "-q", "-o", dir + "/none.jsonl"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("async.yaml: step 'color' is asynchronous: its jobs go to a memory"), std::string::npos) << r.err;

  r = test::RunTool("percas", {"query", memory, examine(1)});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("examine through the queue needs --pipeline FILE"), std::string::npos) << r.err;
  r = test::RunTool("percas", {"query", memory,
                               R"({"examine": {"object": ")" + id + R"(", "attributes": ["model"], "queue": true}})",
                               "-p", dir + "/async.yaml"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("declares 'model' (its asynchronous steps: color (ColorAnnotator))"), std::string::npos) << r.err;
}

// PSORR off the frame loop: the loop stores the same objects as a loop
// without recognition, and once a worker has run, the remembered objects
// carry the models the live recognition pipeline finds on the same frames.
TEST(WorkerCli, AsynchronousPsorrGivesTheBeliefsTheLiveRecognitionsModels) {
  const std::string dir = test::TempDir("worker_psorr");
  auto r = test::RunTool("percas", {"synth", "--workpieces", "-n", "3", "--seed", "1000", "-o", dir});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string library = dir + "/lib.psorr";
  for (const char *name : {"l_bracket", "flanged_shaft", "boss_block"}) {
    r = test::RunTool("percas", {"model", "add", library, name, dir + "/models/" + name + ".obj"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  // PSORR reads normals: the memory keeps them for its jobs.
  const std::string memory = dir + "/memory.db";
  std::ofstream(dir + "/async.yaml") << "extends: recognition\nname: recognition_async\n"
                                        "memory: {uri: \"sqlite:" << memory << "\", store: [normals]}\n"
                                        "steps:\n  - name: psorr\n    async: true\n    trigger: new_object\n"
                                        "    params: {library: " << library << "}\n"
                                        "  - annotator: GeometryAnnotator\n  - annotator: IdentityResolution\n";
  std::ofstream(dir + "/without.yaml") << "extends: recognition\nname: without\nsteps:\n  - name: psorr\n"
                                          "    remove: true\n  - annotator: GeometryAnnotator\n"
                                          "  - annotator: IdentityResolution\n";
  r = test::RunTool("percas", {"run", dir + "/async.yaml", "-i", dir + "/pcd", "-q", "-o", dir + "/async.jsonl"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::RunTool("percas", {"run", dir + "/without.yaml", "-i", dir + "/pcd", "-q", "-o", dir + "/without.jsonl"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::RunTool("percas", {"run", test::SourceDir() + "/pipelines/recognition.yaml", "--set", "psorr.library=" + library,
                               "-i", dir + "/pcd", "-q", "-o", dir + "/live.jsonl"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::istringstream a(test::ReadTextFile(dir + "/async.jsonl")), b(test::ReadTextFile(dir + "/without.jsonl")),
      c(test::ReadTextFile(dir + "/live.jsonl"));
  std::string la, lb, lc;
  std::multiset<std::string> live_models;
  while (std::getline(a, la) && std::getline(b, lb) && std::getline(c, lc)) {
    const json fa = json::parse(la), fb = json::parse(lb), fc = json::parse(lc);
    ASSERT_EQ(fa["objects"].size(), fb["objects"].size());
    for (std::size_t k = 0; k < fa["objects"].size(); ++k) {
      EXPECT_EQ(fa["objects"][k]["points"], fb["objects"][k]["points"]);
      EXPECT_FALSE(fa["objects"][k].contains("recognition")) << "PSORR ran in the loop";
    }
    for (const auto &o : fc["objects"]) {
      if (o.contains("recognition")) live_models.insert(o["recognition"]["model"].get<std::string>());
    }
  }
  ASSERT_FALSE(live_models.empty());
  r = test::RunTool("percas", {"worker", memory, "-p", dir + "/async.yaml", "--until-idle", "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto stats = json::parse(test::RunTool("percas", {"jobs", "stats", memory}).out);
  EXPECT_EQ(stats["quarantined"], 0);
  EXPECT_GT(stats["done"].get<int>(), 0);
  const auto after = json::parse(test::RunTool("percas", {"query", memory, R"({"detect": {"state": "any"}})"}).out);
  std::multiset<std::string> remembered_models;
  for (const auto &o : after["objects"]) {
    if (o.contains("model")) remembered_models.insert(o["model"].get<std::string>());
  }
  std::printf("live recognitions over the frames: %zu; remembered objects with a model after the worker: %zu of %zu\n",
              live_models.size(), remembered_models.size(), after["objects"].size());
  // Each remembered model is one the live pipeline recognised.
  ASSERT_FALSE(remembered_models.empty());
  for (const auto &m : remembered_models) EXPECT_TRUE(live_models.count(m)) << m;
}

} // namespace
} // namespace percas
