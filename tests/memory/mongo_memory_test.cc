// The MongoDB store against a real MongoDB-wire server: scripts/test.sh
// starts CongoDB (tools/congodb) and exports PERCAS_TEST_MONGODB_URI.
#include <gtest/gtest.h>

#include <fcntl.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>

#include "percas/error.h"
#include "percas/memory/memory_source.h"
#include "percas/memory/perceptual_memory.h"
#include "percas/registry.h"
#include "percas/types/feature_json.h"
#include "percas/typesystem/plane.h"
#include "stored_frame.h"
#include "support/test_support.h"

namespace percas {
namespace {

#define PERCAS_REQUIRE_MONGODB(var, name)                                                        \
  const std::string var = test::TestDatabaseUri(name);                                                 \
  if (var.empty()) GTEST_SKIP() << "PERCAS_TEST_MONGODB_URI is not set (scripts/test.sh starts " \
                                   "a CongoDB server and sets it)"

Cas Frame(std::uint64_t index, std::int64_t stamp_ns) { return test::StoredFrame(index, stamp_ns); }

TEST(MongoMemory, FramesRoundTripThroughTheServer) {
  PERCAS_REQUIRE_MONGODB(uri, "roundtrip");
  const Registry registry;
  auto memory = OpenMemory(uri);
  std::vector<std::string> ids;
  for (std::uint64_t i = 0; i < 4; ++i) {
    SceneInfo info;
    info.pipeline = "tabletop";
    ids.push_back(memory->StoreScene(Frame(i, 2'000'000'000LL + 1'000'000'000LL * static_cast<std::int64_t>(i)), info));
  }
  const auto listed = memory->ListScenes();
  ASSERT_EQ(listed.size(), 4u);
  EXPECT_EQ(listed[2].id, ids[2]);
  EXPECT_EQ(listed[2].time_ns, 4'000'000'000LL);
  EXPECT_EQ(listed[2].hypotheses, 1);
  SceneQuery query;
  query.from_ns = 3'000'000'000LL;
  query.to_ns = 4'000'000'000LL;
  EXPECT_EQ(memory->ListScenes(query).size(), 2u);

  const Cas original = Frame(3, 5'000'000'000LL);
  const DecodedScene back = LoadScene(*memory, ids[3], registry);
  EXPECT_EQ(back.cas.stamp_ns(), 5'000'000'000LL);
  EXPECT_EQ(std::memcmp(back.cas.cloud()->positions().data(), original.cloud()->positions().data(),
                        original.cloud()->size() * 12), 0);
  ASSERT_EQ(back.cas.scene_annotations().size(), 1u);
  EXPECT_EQ(FeaturesToJson(*back.cas.scene_annotations()[0].value), FeaturesToJson(*original.scene_annotations()[0].value));
  EXPECT_EQ(back.cas.hypotheses().front().indices(), original.hypotheses().front().indices());
  EXPECT_THROW(memory->LoadSceneDocument("000000000000000000000000"), Error);

  // Objects are replaced by identity, and come back without binary fields.
  memory->PutObject({"mug-1", "present", 5'000'000, 7'000'000, {}, {}, {}});
  memory->PutObject({"mug-1", "gone", 5'000'000, 9'000'000, {}, {}, {}});
  const auto objects = memory->ListObjects();
  ASSERT_EQ(objects.size(), 1u);
  EXPECT_EQ(objects[0].state, "gone");
  EXPECT_EQ(objects[0].last_seen_ns, 9'000'000);
  // A late merge: stored under its oldest identity, the newer one's document goes.
  memory->PutObject({"mug-7", "present", 8'000'000, 9'500'000, {}, {}, {}});
  StoredObject merged{"mug-1", "present", 5'000'000, 9'500'000, {}, {}, {}};
  merged.aliases = {"mug-7"};
  memory->PutObject(merged);
  const auto after = memory->ListObjects();
  ASSERT_EQ(after.size(), 1u);
  EXPECT_EQ(after[0].id, "mug-1");
  EXPECT_EQ(after[0].aliases, (std::vector<std::string>{"mug-7"}));
  // The former identity still finds the object, and a result a worker
  // reports under it lands there.
  const auto former = memory->FindObject("mug-7");
  ASSERT_TRUE(former);
  EXPECT_EQ(former->id, "mug-1");
  EXPECT_FALSE(memory->FindObject("mug-8"));
  ASSERT_TRUE(memory->MergeObjectAttributes("mug-7", {{"shape", "cylinder", 0, 0.8f, "shape", 10, "f10", 10}}));
  const auto with_shape = memory->FindObject("mug-1");
  ASSERT_TRUE(with_shape);
  EXPECT_EQ(with_shape->attributes.size(), 1u);
  EXPECT_EQ(memory->ListObjects().size(), 1u);
  EXPECT_EQ(memory->Stats().scenes, 4);
}

// A 1280×1024 frame with colours, normals, colour and depth images is a
// 40 MB document, past MongoDB's 16 MB limit: it goes through GridFS and
// comes back whole, and exports as one document.
// No password reaches a message: the URI is shown with *** in its place.
TEST(MemoryUri, CredentialsAreRedactedWhereverAUriIsShown) {
  EXPECT_EQ(RedactUri("mongodb://robot:s3cret@db.example:27017/percas"), "mongodb://robot:***@db.example:27017/percas");
  EXPECT_EQ(RedactUri("mongodb://db.example/percas"), "mongodb://db.example/percas");
  EXPECT_EQ(RedactUri("mongodb://user@host/db"), "mongodb://user@host/db");
  EXPECT_EQ(RedactUri("failed: 'mongodb://a:b@h1,h2/db?authSource=admin' said no"),
            "failed: 'mongodb://a:***@h1,h2/db?authSource=admin' said no");
  EXPECT_EQ(RedactUri("sqlite:/tmp/mem.db"), "sqlite:/tmp/mem.db");
  // A dead server with credentials in the URI: the error names it without them.
  const auto r = test::RunTool("percas", {"memory", "stats", "mongodb://robot:s3cret@127.0.0.1:1/percas?serverSelectionTimeoutMS=300"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(r.err.find("s3cret"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("mongodb://robot:***@127.0.0.1:1/percas"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("DEBUG"), std::string::npos) << r.err;
}

TEST(MongoMemory, ReadOnlyNeedsAnExistingMemoryAndReadsIt) {
  PERCAS_REQUIRE_MONGODB(uri, "read_only");
  try {
    OpenMemory(uri, MemoryAccess::kReadOnly);
    FAIL() << "an empty database opened read-only";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("holds no percas memory"), std::string::npos) << e.what();
  }
  OpenMemory(uri)->StoreScene(Frame(0, 1'000'000'000), {});
  auto reader = OpenMemory(uri, MemoryAccess::kReadOnly);
  EXPECT_EQ(reader->ListScenes().size(), 1u);
}

TEST(MongoMemory, ScenesOverSixteenMegabytesGoThroughGridFs) {
  PERCAS_REQUIRE_MONGODB(uri, "gridfs");
  Cas cas = Frame(0, 7'000'000'000LL);
  PointCloud big = test::MakePlaneCloud(1280, 1024, 1.5f);
  big.colors().assign(big.size(), Rgb{10, 200, 30});
  big.EnableNormals();
  for (std::size_t i = 0; i < big.size(); ++i) big.normals()[i] = {0.f, static_cast<float>(i % 7) * 0.1f, -1.f};
  cas.cloud() = std::move(big);
  cas.depth() = Image(1280, 1024, PixelFormat::kMono16);
  cas.color() = Image(1280, 1024, PixelFormat::kRgb8);
  for (std::size_t i = 0; i < cas.color()->byte_size(); ++i) cas.color()->data()[i] = static_cast<std::uint8_t>(i * 13);
  auto memory = OpenMemory(uri);
  SceneCodecOptions with_normals;
  with_normals.store_normals = true;
  const std::string id = memory->StoreScene(cas, {}, with_normals);
  const auto listed = memory->ListScenes();
  ASSERT_EQ(listed.size(), 1u);
  EXPECT_EQ(listed[0].id, id);
  EXPECT_GT(listed[0].bytes, 16 * 1024 * 1024);
  EXPECT_EQ(listed[0].hypotheses, 1);
  const Registry registry;
  const DecodedScene back = LoadScene(*memory, id, registry);
  ASSERT_EQ(back.cas.cloud()->size(), cas.cloud()->size());
  EXPECT_EQ(std::memcmp(back.cas.cloud()->normals().data(), cas.cloud()->normals().data(), cas.cloud()->size() * 12), 0);
  EXPECT_EQ(std::memcmp(back.cas.color()->data(), cas.color()->data(), cas.color()->byte_size()), 0);
  std::size_t exported = 0, largest = 0;
  memory->ForEachDocument("scenes", [&](const std::uint8_t*, std::size_t size) {
    ++exported;
    largest = std::max(largest, size);
  });
  EXPECT_EQ(exported, 1u);
  EXPECT_EQ(largest, memory->LoadSceneDocument(id).size());
  EXPECT_GT(largest, 16u * 1024 * 1024);
}

TEST(MongoMemory, ReplayLayersAndExportImportBetweenStores) {
  PERCAS_REQUIRE_MONGODB(uri, "replay");
  const std::string dir = test::TempDir("mongo_replay");
  ASSERT_EQ(test::RunTool("percas", {"synth", "--out", dir + "/scene", "-n", "2", "--width", "160", "--height",
                                     "120", "--seed", "98", "--no-flat"}).exit_code, 0);
  const auto run = test::RunTool("percas", {"run", test::SourceDir() + "/pipelines/tabletop.yaml", "--input",
                                            dir + "/scene/pcd", "--memory", uri, "-q", "-o", dir + "/a.jsonl"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const auto replay = test::RunTool("percas", {"run", test::SourceDir() + "/pipelines/replay_esf.yaml", "--input",
                                               uri, "--memory", uri, "-q", "-o", dir + "/b.jsonl"});
  ASSERT_EQ(replay.exit_code, 0) << replay.err;
  const auto registry = test::RegistryWithTestPlugins();
  auto mongo = OpenMemory(uri);
  const auto scenes = mongo->ListScenes();
  ASSERT_EQ(scenes.size(), 2u);
  for (const auto& s : scenes) EXPECT_EQ(mongo->LoadSceneLayers(s.id).size(), 1u);

  // MongoDB -> export -> SQLite -> export -> a second MongoDB database.
  ASSERT_EQ(test::RunTool("percas", {"memory", "export", uri, dir + "/from_mongo"}).exit_code, 0);
  ASSERT_EQ(test::RunTool("percas", {"memory", "import", dir + "/copy.db", dir + "/from_mongo"}).exit_code, 0);
  ASSERT_EQ(test::RunTool("percas", {"memory", "export", dir + "/copy.db", dir + "/from_sqlite"}).exit_code, 0);
  const std::string second = test::TestDatabaseUri("replay_copy");
  ASSERT_EQ(test::RunTool("percas", {"memory", "import", second, dir + "/from_sqlite"}).exit_code, 0);
  const auto sqlite = OpenMemory(dir + "/copy.db");
  const auto mongo2 = OpenMemory(second);
  for (const auto& s : scenes) {
    const DecodedScene a = LoadScene(*mongo, s.id, *registry);
    const DecodedScene b = LoadScene(*sqlite, s.id, *registry);
    const DecodedScene c = LoadScene(*mongo2, s.id, *registry);
    ASSERT_EQ(b.cas.hypotheses().size(), a.cas.hypotheses().size());
    ASSERT_EQ(c.cas.hypotheses().size(), a.cas.hypotheses().size());
    for (std::size_t h = 0; h < a.cas.hypotheses().size(); ++h) {
      const auto& ha = a.cas.hypotheses()[h].annotations();
      const auto& hc = c.cas.hypotheses()[h].annotations();
      ASSERT_EQ(hc.size(), ha.size());
      ASSERT_EQ(b.cas.hypotheses()[h].annotations().size(), ha.size());
      for (std::size_t k = 0; k < ha.size(); ++k) {
        EXPECT_EQ(FeaturesToJson(*hc[k].value), FeaturesToJson(*ha[k].value)) << ha[k].value->type_name();
      }
    }
  }
}

TEST(MongoMemory, ADeadServerIsAClearErrorWithinTheTimeout) {
  const auto start = std::chrono::steady_clock::now();
  try {
    OpenMemory("mongodb://127.0.0.1:9/percas?serverSelectionTimeoutMS=300");
    FAIL() << "connected to a closed port";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("mongodb://127.0.0.1:9/percas?serverSelectionTimeoutMS=300: the MongoDB "
                                         "server does not answer"),
              std::string::npos)
        << e.what();
  }
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(10));
  EXPECT_THROW(OpenMemory("mongodb://"), ConfigError);
  // The driver came with the store module, on the first mongodb:// open.
  std::ifstream maps("/proc/self/maps");
  const std::string mapped((std::istreambuf_iterator<char>(maps)), std::istreambuf_iterator<char>());
  EXPECT_NE(mapped.find("percas_mongodb.so"), std::string::npos);
  EXPECT_NE(mapped.find("libmongoc"), std::string::npos);
}

}  // namespace
}  // namespace percas

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <set>
#include <thread>

namespace percas {
namespace {

pid_t StartCongo(int port, const std::string& data_dir, const std::string& log) {
  const pid_t pid = fork();
  if (pid == 0) {
    const std::string dir = test::SourceDir() + "/tools/congodb";
    if (chdir(dir.c_str()) != 0) _exit(126);
    const std::string port_text = std::to_string(port);
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    if (data_dir.empty()) {
      execlp("node", "node", "server.mjs", port_text.c_str(), static_cast<char*>(nullptr));
    } else {
      execlp("node", "node", "server.mjs", port_text.c_str(), data_dir.c_str(), static_cast<char*>(nullptr));
    }
    _exit(127);
  }
  return pid;
}

bool WaitForServer(const std::string& uri) {
  for (int i = 0; i < 100; ++i) {
    try {
      OpenMemory(uri);
      return true;
    } catch (const Error&) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  }
  return false;
}

struct RestartRun {
  std::string dir;
  std::string uri;
  int frames = 0;
  pid_t run = -1;
};

RestartRun StartRun(const std::string& name, int port, int frames) {
  RestartRun r;
  r.dir = test::TempDir(name);
  r.frames = frames;
  EXPECT_EQ(test::RunTool("percas", {"synth", "--out", r.dir + "/scene", "-n", std::to_string(frames), "--width",
                                     "320", "--height", "240", "--seed", "99"}).exit_code, 0);
  r.uri = "mongodb://127.0.0.1:" + std::to_string(port) +
          "/percas_restart?serverSelectionTimeoutMS=300&socketTimeoutMS=500";
  return r;
}

void LaunchPercas(RestartRun& r) {
  r.run = fork();
  if (r.run == 0) {
    const std::string percas = test::BinaryDir() + "/bin/percas";
    const std::string pipeline = test::SourceDir() + "/pipelines/tabletop.yaml";
    const std::string input = r.dir + "/scene/pcd", spill = r.dir + "/spill.db", out = r.dir + "/out.jsonl",
                      err = r.dir + "/run.err";
    const int fd = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 2);
    execl(percas.c_str(), "percas", "run", pipeline.c_str(), "--input", input.c_str(), "--memory", r.uri.c_str(),
          "--memory-spill", spill.c_str(), "-o", out.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
}

void WaitForScenes(const std::string& uri, std::size_t count) {
  auto memory = OpenMemory(uri);
  for (int i = 0; i < 1000 && memory->ListScenes().size() < count; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

// Every frame stored exactly once, in the server or in the spill file.
void ExpectEveryFrameOnce(const RestartRun& r) {
  int status = 0;
  waitpid(r.run, &status, 0);
  const std::string err = test::ReadTextFile(r.dir + "/run.err");
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << err;
  EXPECT_NE(err.find("retrying"), std::string::npos) << err;
  std::set<std::string> in_server, in_spill;
  std::size_t server_documents = 0;
  for (const auto& s : OpenMemory(r.uri)->ListScenes()) {
    in_server.insert(s.id);
    ++server_documents;
  }
  if (std::filesystem::exists(r.dir + "/spill.db")) {
    EXPECT_NE(err.find("spilling waiting scenes to"), std::string::npos) << err;
    for (const auto& s : OpenMemory(r.dir + "/spill.db")->ListScenes()) EXPECT_TRUE(in_spill.insert(s.id).second);
  }
  std::set<std::string> all = in_server;
  for (const auto& id : in_spill) EXPECT_FALSE(in_server.count(id)) << id << " is in both stores";
  all.insert(in_spill.begin(), in_spill.end());
  EXPECT_EQ(all.size(), static_cast<std::size_t>(r.frames)) << "frames were lost\n" << err;
  if (server_documents > in_server.size()) {
    // A write whose acknowledgement timed out was retried after its first
    // attempt had landed. Real MongoDB rejects the second with E11000 (taken
    // as success); CongoDB does not enforce unique _id, so it keeps both.
    std::printf("CongoDB gap: %zu retried inserts stored twice (no unique _id)\n",
                server_documents - in_server.size());
  }
}

// The server stops answering in the middle of a run (frozen with SIGSTOP,
// as a hung or partitioned server looks to a client) and comes back: the run
// goes on, retries, spills what does not fit in its queue, and stores every
// frame exactly once.
TEST(MongoMemory, ServerUnreachableMidRunLosesNothing) {
  if (std::system("command -v node >/dev/null 2>&1") != 0) GTEST_SKIP() << "node is not installed";
  const int port = 28000 + static_cast<int>(getpid() % 1000);
  RestartRun r = StartRun("mongo_unreachable", port, 90);
  const pid_t server = StartCongo(port, "", r.dir + "/congo.log");
  ASSERT_TRUE(WaitForServer(r.uri)) << test::ReadTextFile(r.dir + "/congo.log");
  LaunchPercas(r);
  WaitForScenes(r.uri, 3);
  kill(server, SIGSTOP);
  std::this_thread::sleep_for(std::chrono::milliseconds(3000));
  kill(server, SIGCONT);
  ExpectEveryFrameOnce(r);
  kill(server, SIGTERM);
  waitpid(server, nullptr, 0);
}

// The server is stopped and started again with the same data directory.
// This needs a server that keeps its data: PERCAS_TEST_MONGOD names one, as
// a command whose {port} and {dbpath} are filled in (for example
// "mongod --port {port} --dbpath {dbpath} --bind_ip 127.0.0.1").
TEST(MongoMemory, ServerRestartedMidRunLosesNothing) {
  const char* mongod = std::getenv("PERCAS_TEST_MONGOD");
  if (!mongod || !*mongod) {
    GTEST_SKIP() << "CongoDB gap: its file storage rewrites a whole collection as JSON on every write (minutes "
                    "for this test), comes back after a restart with strings for datetimes, and loses writes it "
                    "acknowledged just before the stop. Set PERCAS_TEST_MONGOD to a real mongod command to run it.";
  }
  const int port = 29000 + static_cast<int>(getpid() % 1000);
  RestartRun r = StartRun("mongo_restart", port, 90);
  std::filesystem::create_directories(r.dir + "/data");
  std::string command = mongod;
  for (const auto& [key, value] : {std::pair<std::string, std::string>{"{port}", std::to_string(port)},
                                   {"{dbpath}", r.dir + "/data"}}) {
    for (auto at = command.find(key); at != std::string::npos; at = command.find(key)) command.replace(at, key.size(), value);
  }
  const auto start = [&](const std::string& log) {
    const pid_t pid = fork();
    if (pid == 0) {
      const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(fd, 1);
      dup2(fd, 2);
      execl("/bin/sh", "sh", "-c", ("exec " + command).c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
    return pid;
  };
  pid_t server = start(r.dir + "/server1.log");
  ASSERT_TRUE(WaitForServer(r.uri)) << test::ReadTextFile(r.dir + "/server1.log");
  LaunchPercas(r);
  WaitForScenes(r.uri, 3);
  kill(server, SIGTERM);
  waitpid(server, nullptr, 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  server = start(r.dir + "/server2.log");
  ASSERT_TRUE(WaitForServer(r.uri)) << test::ReadTextFile(r.dir + "/server2.log");
  ExpectEveryFrameOnce(r);
  kill(server, SIGTERM);
  waitpid(server, nullptr, 0);
}

// libpercas loads the MongoDB store module from beside itself: a libpercas
// copied without it (a broken install) says which file is missing.
TEST(MongoMemory, AMissingStoreModuleIsAnErrorNamingItsPath) {
  namespace fs = std::filesystem;
  const std::string lib = test::TempDir("mongo_module_missing");
  for (const auto& entry : fs::directory_iterator(test::BinaryDir() + "/lib")) {
    if (entry.path().filename().string().rfind("libpercas.so", 0) == 0) {
      fs::copy(entry.path(), lib + "/" + entry.path().filename().string(), fs::copy_options::copy_symlinks);
    }
  }
  const std::string uri = "mongodb://127.0.0.1:9/percas?serverSelectionTimeoutMS=200";
  const auto r = test::RunProgram("env", {"LD_LIBRARY_PATH=" + lib, test::BinaryDir() + "/bin/percas", "memory", "stats", uri});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("the MongoDB store module " + fs::canonical(lib).string() +
                       "/percas/percas_mongodb.so cannot be loaded"),
            std::string::npos)
      << r.err;
  // With the module in place the same command reaches the (dead) server.
  const auto installed = test::RunTool("percas", {"memory", "stats", uri});
  EXPECT_EQ(installed.exit_code, 1) << installed.err;
  EXPECT_NE(installed.err.find("the MongoDB server does not answer"), std::string::npos) << installed.err;
}

}  // namespace
}  // namespace percas
