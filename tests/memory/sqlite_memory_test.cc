#include <gtest/gtest.h>

#include <algorithm>
#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <limits>
#include <thread>

#include "percas/error.h"
#include "percas/io/file_limits.h"
#include "percas/engine.h"
#include "percas/io/pcd_io.h"
#include "percas/io/pcd_source.h"
#include "percas/memory/memory_recorder.h"
#include "percas/memory/perceptual_memory.h"
#include "percas/memory/scene_codec.h"
#include "percas/pipeline/pipeline_loader.h"
#include "percas/registry.h"
#include "percas/typesystem/global_descriptor.h"
#include "percas/typesystem/plane.h"
#include "stored_frame.h"
#include "support/test_support.h"

namespace percas {
namespace {

namespace fs = std::filesystem;

Cas Frame(std::uint64_t index, std::int64_t stamp_ns) { return test::StoredFrame(index, stamp_ns); }

std::string IntegrityOf(const std::string& path) {
  sqlite3* db = nullptr;
  sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr);
  std::string result;
  sqlite3_stmt* stmt = nullptr;
  if (sqlite3_prepare_v2(db, "PRAGMA integrity_check", -1, &stmt, nullptr) == SQLITE_OK && sqlite3_step(stmt) == SQLITE_ROW) {
    result = reinterpret_cast<const char*>(sqlite3_column_text(stmt, 0));
  } else {
    result = sqlite3_errmsg(db);
  }
  sqlite3_finalize(stmt);
  sqlite3_close(db);
  return result;
}

std::string ErrorOpening(const std::string& uri) {
  try {
    auto memory = OpenMemory(uri);
    memory->Stats();
    memory->ListScenes();
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

bool ProcessHasMapped(const std::string& library) {
  std::ifstream maps("/proc/self/maps");
  std::string line;
  while (std::getline(maps, line)) {
    if (line.find(library) != std::string::npos) return true;
  }
  return false;
}

// libmongoc creates /dev/shm/mongoc-PID when it is loaded, leaves it behind
// when the process is killed, and warns on stderr when a later process gets
// that PID: a program not using MongoDB must not load it.
TEST(SqliteMemory, AProgramNotUsingMongoDbNeverLoadsItsDriver) {
  const std::string path = test::TempDir("sqlite_memory_no_mongoc") + "/mem.db";
  auto memory = OpenMemory("sqlite:" + path);
  memory->StoreScene(Frame(0, 1'000'000'000LL), SceneInfo{});
  ASSERT_EQ(memory->ListScenes().size(), 1u);
  ASSERT_TRUE(ProcessHasMapped("libpercas"));
  // Not loaded means no segment of this process's making. (Whether
  // /dev/shm/mongoc-PID exists says nothing: a killed process of the same
  // PID may have left one.)
  EXPECT_FALSE(ProcessHasMapped("libmongoc"));
}

TEST(SqliteMemory, StoresListsAndLoadsFramesAndSurvivesReopening) {
  const std::string path = test::TempDir("sqlite_memory") + "/mem.db";
  const Registry registry;
  std::vector<std::string> ids;
  {
    auto memory = OpenMemory("sqlite:" + path);
    for (std::uint64_t i = 0; i < 5; ++i) {
      SceneInfo info;
      info.pipeline = "tabletop";
      info.timings = {{"planes", 1.5 * static_cast<double>(i)}};
      ids.push_back(memory->StoreScene(Frame(i, 1'000'000'000LL * (10 + static_cast<std::int64_t>(i))), info));
      EXPECT_EQ(ids.back().size(), 24u);
    }
  }
  auto memory = OpenMemory(path);  // a plain path is the embedded store too
  const MemoryStats stats = memory->Stats();
  EXPECT_EQ(stats.scenes, 5);
  EXPECT_EQ(stats.objects, 0);
  EXPECT_EQ(stats.first_ns, 10'000'000'000LL);
  EXPECT_EQ(stats.last_ns, 14'000'000'000LL);
  SceneQuery query;
  query.from_ns = 11'000'000'000LL;
  query.to_ns = 13'000'000'000LL;
  const auto listed = memory->ListScenes(query);
  ASSERT_EQ(listed.size(), 3u);
  EXPECT_EQ(listed[0].id, ids[1]);
  EXPECT_EQ(listed[2].frame_id, "frame_3");
  EXPECT_EQ(listed[2].hypotheses, 1);
  EXPECT_EQ(listed[2].pipeline, "tabletop");

  const DecodedScene scene = LoadScene(*memory, ids[3], registry);
  EXPECT_EQ(scene.info.id, ids[3]);
  EXPECT_EQ(scene.cas.frame_index(), 3u);
  EXPECT_EQ(scene.cas.cloud()->positions()[40], Frame(3, 0).cloud()->positions()[40]);
  ASSERT_EQ(scene.cas.Select<Plane>().size(), 1u);
  EXPECT_EQ(scene.cas.Select<Plane>()[0]->inlier_count, 703);
  EXPECT_EQ(scene.info.timings[0].ms, 4.5);
  EXPECT_THROW(memory->LoadSceneDocument("000000000000000000000000"), Error);
  EXPECT_EQ(IntegrityOf(path), "ok");
}

TEST(SqliteMemory, ObjectsAreUpsertedByIdentity) {
  const std::string path = test::TempDir("sqlite_objects") + "/mem.db";
  auto memory = OpenMemory(path);
  memory->PutObject({"mug-1", "present", 5, 7, {5, 0, 0, 0, 0}, {}, {}});
  memory->PutObject({"mug-1", "gone", 5, 9, {5, 0, 0, 0, 0}, {}, {}});
  memory->PutObject({"box-2", "occluded", 6, 6, {5, 0, 0, 0, 0}, {}, {}});
  const auto objects = memory->ListObjects();
  ASSERT_EQ(objects.size(), 2u);
  EXPECT_EQ(objects[0].id, "mug-1");
  EXPECT_EQ(objects[0].state, "gone");
  EXPECT_EQ(objects[0].last_seen_ns, 9);
  EXPECT_EQ(memory->Stats().objects, 2);
}

// A late merge: the object is stored under its oldest identity, naming the
// newer one it was known by, whose document (and query rows) go.
TEST(SqliteMemory, AnObjectStoredWithAliasesReplacesTheirDocuments) {
  const std::string path = test::TempDir("sqlite_aliases") + "/mem.db";
  auto memory = OpenMemory(path);
  StoredObject later{"mug-7", "present", 8, 9, {}, {"world", {1, 0, 0}, {0, 0, 0, 1}, {0.1, 0.1, 0.1}}, {}};
  later.attributes.push_back({"color", "red", 0, 0.9f, "color", 9, "f9", 9});
  memory->PutObject(later);
  memory->PutObject({"box-2", "present", 6, 9, {}, {}, {}});
  StoredObject mug{"mug-1", "present", 5, 9, {}, later.pose, later.attributes};
  mug.aliases = {"mug-7"};
  memory->PutObject(mug);
  const auto objects = memory->ListObjects();
  ASSERT_EQ(objects.size(), 2u);
  EXPECT_EQ(objects[0].id, "mug-1");
  EXPECT_EQ(objects[0].aliases, (std::vector<std::string>{"mug-7"}));
  EXPECT_EQ(objects[1].id, "box-2");
  EXPECT_TRUE(objects[1].aliases.empty());
  // The former identity still finds the object, and a result a worker
  // reports under it lands there.
  const auto former = memory->FindObject("mug-7");
  ASSERT_TRUE(former);
  EXPECT_EQ(former->id, "mug-1");
  EXPECT_FALSE(memory->FindObject("mug-8"));
  EXPECT_FALSE(memory->FindObject("mug"));  // a name inside the documents, but nobody's identity
  ASSERT_TRUE(memory->MergeObjectAttributes("mug-7", {{"shape", "cylinder", 0, 0.8f, "shape", 10, "f10", 10}}));
  const auto merged = memory->FindObject("mug-1");
  ASSERT_TRUE(merged);
  EXPECT_EQ(merged->attributes.size(), 2u);
  EXPECT_EQ(memory->ListObjects().size(), 2u);
  ObjectQuery red;
  red.where.push_back({"color", AttributeConstraint::Op::kEq, "red", 0});
  const ObjectQueryResult found = memory->FindObjects(red);
  ASSERT_EQ(found.objects.size(), 1u);
  EXPECT_EQ(found.objects[0].id, "mug-1");
  EXPECT_EQ(memory->Stats().objects, 2);
  EXPECT_EQ(IntegrityOf(path), "ok");
}

TEST(SqliteMemory, ForeignTruncatedAndNonDatabaseFilesAreClearErrorsAndLeftUntouched) {
  const std::string dir = test::TempDir("sqlite_foreign");
  // Another application's SQLite database.
  const std::string foreign = dir + "/other.db";
  sqlite3* db = nullptr;
  sqlite3_open(foreign.c_str(), &db);
  sqlite3_exec(db, "CREATE TABLE songs(title TEXT); INSERT INTO songs VALUES ('x');", nullptr, nullptr, nullptr);
  sqlite3_close(db);
  const auto size_before = fs::file_size(foreign);
  EXPECT_EQ(ErrorOpening("sqlite:" + foreign),
            foreign + ": a SQLite database, but not a percas memory (it has no percas_meta table); refusing to change it");
  EXPECT_EQ(fs::file_size(foreign), size_before);

  // A text file.
  const std::string text = dir + "/notes.db";
  test::WriteTextFile(text, std::string(4096, 'x'));
  EXPECT_EQ(ErrorOpening(text), text + ": file is not a database");

  // A memory cut in half (a copy interrupted, a disk full).
  const std::string whole = dir + "/whole.db";
  {
    auto memory = OpenMemory(whole);
    for (std::uint64_t i = 0; i < 20; ++i) memory->StoreScene(Frame(i, 0), {});
  }
  const std::string cut = dir + "/cut.db";
  fs::copy_file(whole, cut);
  fs::resize_file(cut, fs::file_size(whole) / 2);
  const std::string message = ErrorOpening(cut);
  EXPECT_EQ(message.rfind(cut + ": ", 0), 0u) << message;
  EXPECT_NE(message.find("malformed"), std::string::npos) << message;

  EXPECT_EQ(ErrorOpening("mongo://host/db"), "memory 'mongo://host/db': unknown scheme 'mongo' (expected sqlite:PATH or a file path)");
  EXPECT_FALSE(fs::exists(dir + "/absent/mem.db"));
  EXPECT_NE(ErrorOpening(dir + "/absent/mem.db").find("cannot open the memory"), std::string::npos);
}

// Recording is the library's: an executive running RunPipeline chains a
// MemoryRecorder into its frame callback, as `percas run --memory` does.
TEST(MemoryRecorder, RecordsEveryAnalysedFrameOfARun) {
  const std::string dir = test::TempDir("memory_recorder");
  for (int i = 0; i < 3; ++i) {
    WritePcd(dir + "/f" + std::to_string(i) + ".pcd", test::MakePlaneCloud(8, 6, 1.f + 0.1f * static_cast<float>(i)),
             PcdEncoding::kBinary);
  }
  auto registry = test::MinimalTestRegistry();
  Engine engine(ParsePipeline("steps: [{annotator: PointCounter}]\n", "rec.yaml", *registry), *registry);
  auto memory = OpenMemory(dir + "/mem.db");
  MemoryRecorderOptions options;
  options.pipeline = "rec";
  options.writer = DefaultWriterOptions(*memory);
  EXPECT_EQ(options.writer.capacity, 1u);  // the embedded store: one frame in flight
  MemoryRecorder recorder(*memory, options);
  PcdSource source({dir});
  RunPipeline(engine, source, {}, [&](const Cas& cas, const FrameResult& r) { recorder.Record(cas, r); }, nullptr);
  const AsyncWriterSummary written = recorder.Close();
  EXPECT_EQ(written.stored, 3u);
  EXPECT_EQ(written.failed, 0u);
  EXPECT_TRUE(recorder.error().empty());
  const auto scenes = memory->ListScenes();
  ASSERT_EQ(scenes.size(), 3u);
  EXPECT_EQ(scenes[2].frame_index, 2u);
  EXPECT_EQ(scenes[0].source, dir + "/f0.pcd");
}

// An import takes only documents a robot can use: intrinsics and poses that
// are numbers, object states that exist.
TEST(SqliteMemory, ImportRefusesNonFiniteIntrinsicsPosesAndUnknownStates) {
  const std::string dir = test::TempDir("memory_import_values");
  auto target = OpenMemory(dir + "/target.db");
  Cas scene = Frame(1, 5);
  CameraIntrinsics k;
  k.width = 32;
  k.height = 24;
  k.fx = std::numeric_limits<double>::quiet_NaN();
  k.fy = 500;
  scene.intrinsics() = k;
  const EncodedDocument bad_intrinsics = EncodeSceneDocument(scene, {});
  try {
    target->InsertDocument("scenes", bad_intrinsics.bson.data(), bad_intrinsics.bson.size());
    FAIL() << "NaN intrinsics were imported";
  } catch (const TypeError& e) {
    EXPECT_NE(std::string(e.what()).find("intrinsics: need positive sizes"), std::string::npos) << e.what();
  }
  Cas posed = Frame(2, 6);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation().x() = std::numeric_limits<double>::quiet_NaN();
  posed.camera_to_world() = pose;
  const EncodedDocument bad_pose = EncodeSceneDocument(posed, {});
  EXPECT_THROW(target->InsertDocument("scenes", bad_pose.bson.data(), bad_pose.bson.size()), TypeError);
  auto source = OpenMemory(dir + "/source.db");
  StoredObject lost;
  lost.id = "mug-1";
  lost.state = "lost";
  source->PutObject(lost);
  source->ForEachDocument("objects", [&](const std::uint8_t* data, std::size_t size) {
    try {
      target->InsertDocument("objects", data, size);
      ADD_FAILURE() << "an unknown object state was imported";
    } catch (const TypeError& e) {
      EXPECT_STREQ(e.what(), "state: 'lost' is not an object state (present, occluded, gone)");
    }
  });
  EXPECT_EQ(target->Stats().scenes, 0);
  EXPECT_EQ(target->Stats().objects, 0);
}

// A memory at `path` holding the objects `ids`, each present, with the
// document of `damaged` overwritten by 5 bytes that are not BSON (as a disk
// error or another program's write leaves it).
void WriteMemoryWithDamagedObject(const std::string& path, const std::vector<std::string>& ids,
                                  const std::string& damaged) {
  {
    auto memory = OpenMemory(path);
    for (const auto& id : ids) {
      StoredObject object;
      object.id = id;
      object.state = "present";
      memory->PutObject(object);
    }
  }
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  const std::string sql = "UPDATE objects SET doc = x'0500000001' WHERE id = '" + damaged + "'";
  ASSERT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(db);
}

// A damaged object document (a disk error, another program's write) names
// itself and its memory instead of failing every command anonymously.
TEST(SqliteMemory, ADamagedObjectDocumentIsNamed) {
  const std::string path = test::TempDir("memory_damaged_object") + "/mem.db";
  WriteMemoryWithDamagedObject(path, {"cup-7"}, "cup-7");
  try {
    OpenMemory(path)->ListObjects();
    FAIL() << "a damaged object document was listed";
  } catch (const IoError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(path + ": stored object 'cup-7': ", 0), 0u) << e.what();
  }
}

// Export wrote a damaged document into the dump and exited 0; import then
// refused the dump. Now the damaged one is named and left out, the others
// are written, and the command fails.
TEST(MemoryCli, ExportLeavesOutAndNamesDocumentsItCannotRead) {
  const std::string dir = test::TempDir("memory_export_damaged");
  const std::string path = dir + "/mem.db";
  WriteMemoryWithDamagedObject(path, {"cup-1", "cup-2", "cup-3"}, "cup-2");
  const auto exported = test::RunTool("percas", {"memory", "export", path, dir + "/dump"});
  EXPECT_EQ(exported.exit_code, 1) << exported.out << exported.err;
  EXPECT_NE(exported.err.find("objects document 1 (5 bytes) cannot be read and is not exported: "), std::string::npos)
      << exported.err;
  EXPECT_NE(exported.err.find("1 unreadable documents were left out of the export"), std::string::npos) << exported.err;
  EXPECT_NE(exported.out.find("objects.bson: 2 documents"), std::string::npos) << exported.out;
  // What was written imports whole.
  const auto imported = test::RunTool("percas", {"memory", "import", dir + "/copy.db", dir + "/dump"});
  ASSERT_EQ(imported.exit_code, 0) << imported.err;
  std::vector<std::string> ids;
  for (const auto& o : OpenMemory(dir + "/copy.db")->ListObjects()) ids.push_back(o.id);
  std::sort(ids.begin(), ids.end());
  EXPECT_EQ(ids, (std::vector<std::string>{"cup-1", "cup-3"}));
}

// Commands that only read a memory must not create one where the user
// mistyped a path, nor change the file they read.
TEST(SqliteMemory, ReadingAMissingMemoryFailsAndCreatesNothing) {
  const std::string dir = test::TempDir("sqlite_read_only");
  const std::string absent = dir + "/typo.db";
  try {
    OpenMemory(absent, MemoryAccess::kReadOnly);
    FAIL() << "a missing memory opened read-only";
  } catch (const IoError& e) {
    EXPECT_STREQ(e.what(), (absent + ": no such memory (reading a memory does not create one)").c_str());
  }
  EXPECT_FALSE(fs::exists(absent));
  for (const char* action : {"stats", "ls"}) {
    const auto r = test::RunTool("percas", {"memory", action, absent});
    EXPECT_NE(r.exit_code, 0) << action;
    EXPECT_NE(r.err.find("no such memory"), std::string::npos) << action << ": " << r.err;
  }
  EXPECT_NE(test::RunTool("percas", {"memory", "show", absent, "000000000000000000000000"}).exit_code, 0);
  EXPECT_NE(test::RunTool("percas", {"memory", "export", absent, dir + "/dump"}).exit_code, 0);
  EXPECT_FALSE(fs::exists(absent));
  // A dump document over the document limit is refused before it is read
  // (a sparse file: no disk is used); the file is read one document at a
  // time, never whole.
  fs::create_directories(dir + "/huge-dump");
  {
    const std::uint32_t claimed = static_cast<std::uint32_t>(kMaxDocumentBytes + 1);
    std::ofstream huge(dir + "/huge-dump/scenes.bson", std::ios::binary);
    const char prefix[4] = {static_cast<char>(claimed & 0xff), static_cast<char>(claimed >> 8 & 0xff),
                            static_cast<char>(claimed >> 16 & 0xff), static_cast<char>(claimed >> 24 & 0xff)};
    huge.write(prefix, 4);
  }
  fs::resize_file(dir + "/huge-dump/scenes.bson", kMaxDocumentBytes + 16);
  const auto huge = test::RunTool("percas", {"memory", "import", dir + "/huge.db", dir + "/huge-dump"});
  EXPECT_NE(huge.exit_code, 0);
  EXPECT_NE(huge.err.find("scenes.bson: document at byte 0 claims 1.1 GB, more than the 1 GiB limit for one document"),
            std::string::npos)
      << huge.err;
  fs::remove(dir + "/huge-dump/scenes.bson");
  const auto import = test::RunTool("percas", {"memory", "import", dir + "/new.db", dir + "/no-such-dump"});
  EXPECT_NE(import.exit_code, 0);
  EXPECT_NE(import.err.find("no-such-dump: no such directory to import"), std::string::npos) << import.err;
  EXPECT_FALSE(fs::exists(dir + "/new.db"));

  // An existing memory reads the same through a read-only handle, and its
  // file is not touched.
  const std::string path = dir + "/mem.db";
  { OpenMemory(path)->StoreScene(Frame(1, 5), {}); }
  const auto written = fs::last_write_time(path);
  const auto size = fs::file_size(path);
  auto reader = OpenMemory(path, MemoryAccess::kReadOnly);
  EXPECT_EQ(reader->Stats().scenes, 1);
  EXPECT_EQ(reader->ListScenes().size(), 1u);
  StoredObject object;
  object.id = "mug-1";
  EXPECT_THROW(reader->PutObject(object), Error);
  EXPECT_EQ(fs::file_size(path), size);
  EXPECT_EQ(fs::last_write_time(path), written);
  // An empty file is nobody's memory either.
  const std::string empty = dir + "/empty.db";
  test::WriteTextFile(empty, "");
  EXPECT_THROW(OpenMemory(empty, MemoryAccess::kReadOnly), IoError);
}

// A run, its identity step and a reader may all open a new file at once:
// they serialise on the schema's creation instead of failing with "locked".
TEST(SqliteMemory, ProcessesOpeningANewFileAtOnceAllSucceed) {
  for (int round = 0; round < 5; ++round) {
    const std::string db = test::TempDir("sqlite_race") + "/mem.db";
    std::vector<pid_t> children;
    for (int k = 0; k < 4; ++k) {
      const pid_t child = fork();
      ASSERT_GE(child, 0);
      if (child == 0) {
        try {
          auto memory = OpenMemory(db);
          StoredObject object;
          object.id = "obj-" + std::to_string(k);
          object.state = "present";
          memory->PutObject(object);
          _exit(memory->Stats().objects >= 1 ? 0 : 2);
        } catch (const std::exception& e) {
          std::fprintf(stderr, "open %d: %s\n", k, e.what());
          _exit(1);
        }
      }
      children.push_back(child);
    }
    for (pid_t child : children) {
      int status = 0;
      waitpid(child, &status, 0);
      EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "round " << round;
    }
    EXPECT_EQ(OpenMemory(db)->Stats().objects, 4);
  }
}

// A run killed with SIGKILL while it stores frames loses at most the frame
// in flight: the file passes SQLite's integrity check and every scene it
// lists decodes.
TEST(SqliteMemory, KillNineMidRunLosesAtMostTheFrameInFlight) {
  const std::string dir = test::TempDir("sqlite_kill");
  const auto made = test::RunTool("percas", {"synth", "--out", dir + "/scene", "-n", "40", "--width", "160",
                                             "--height", "120", "--seed", "90"});
  ASSERT_EQ(made.exit_code, 0) << made.err;
  const std::string db = dir + "/mem.db";
  const std::string percas = test::BinaryDir() + "/bin/percas";
  const std::string pipeline = test::SourceDir() + "/pipelines/tabletop.yaml";
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    const std::string input = dir + "/scene/pcd";
    const std::string memory = "sqlite:" + db;
    const std::string output = dir + "/out.jsonl";
    execl(percas.c_str(), "percas", "run", pipeline.c_str(), "--input", input.c_str(), "--memory", memory.c_str(),
          "-q", "-o", output.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  // Wait until a few scenes are committed, then kill without warning.
  std::int64_t seen = 0;
  for (int i = 0; i < 600 && seen < 5; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (!fs::exists(db)) continue;
    try {
      seen = OpenMemory(db)->Stats().scenes;
    } catch (const Error&) {
      seen = 0;  // the schema is being created
    }
  }
  kill(child, SIGKILL);
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the run finished before it could be killed";
  EXPECT_GE(seen, 5);

  EXPECT_EQ(IntegrityOf(db), "ok");
  const auto memory = OpenMemory(db);
  const auto scenes = memory->ListScenes();
  EXPECT_GE(static_cast<std::int64_t>(scenes.size()), seen);
  EXPECT_LT(scenes.size(), 40u);
  const auto registry = test::RegistryWithTestPlugins();
  for (const auto& s : scenes) {
    const DecodedScene scene = LoadScene(*memory, s.id, *registry);
    EXPECT_EQ(scene.cas.frame_index(), s.frame_index);
  }
  // The run can go on where it left off: the same file takes new scenes.
  auto again = OpenMemory(db);
  again->StoreScene(Frame(99, 0), {});
  EXPECT_EQ(again->Stats().scenes, static_cast<std::int64_t>(scenes.size()) + 1);
}

// What `percas memory export` writes decodes with an independent BSON
// implementation (Debian's python3-bson, from PyMongo), and imports into a
// second memory byte for byte.
TEST(MemoryCli, ExportIsMongodumpBsonAndImportsIntoAnotherStore) {
  const std::string dir = test::TempDir("memory_cli");
  ASSERT_EQ(test::RunTool("percas", {"synth", "--out", dir + "/scene", "-n", "3", "--width", "160", "--height",
                                     "120", "--seed", "95"}).exit_code, 0);
  const auto run = test::RunTool("percas", {"run", test::SourceDir() + "/pipelines/tabletop.yaml", "--input",
                                            dir + "/scene/pcd", "--memory", "sqlite:" + dir + "/a.db", "-q",
                                            "-o", dir + "/out.jsonl"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const auto stats = test::RunTool("percas", {"memory", "stats", dir + "/a.db"});
  ASSERT_EQ(stats.exit_code, 0) << stats.err;
  EXPECT_NE(stats.out.find("scenes   3 ("), std::string::npos) << stats.out;
  const auto exported = test::RunTool("percas", {"memory", "export", dir + "/a.db", dir + "/dump"});
  ASSERT_EQ(exported.exit_code, 0) << exported.err;
  EXPECT_NE(exported.out.find("scenes.bson: 3 documents"), std::string::npos) << exported.out;

  if (std::system("/usr/bin/python3 -c 'import bson' 2>/dev/null") == 0) {
    const std::string script = dir + "/check.py";
    test::WriteTextFile(script,
                        "import bson, sys\n"
                        "docs = bson.decode_all(open(sys.argv[1], 'rb').read())\n"
                        "for d in docs:\n"
                        "    c = d['views']['cloud']\n"
                        "    assert c['positions']['dtype'] == 'float32' and c['positions']['byte_order'] == 'little'\n"
                        "    assert len(c['positions']['data']) == c['width'] * c['height'] * 12\n"
                        "print(len(docs), sorted(d['frame']['index'] for d in docs), str(docs[0]['_id']))\n");
    const std::string command = "/usr/bin/python3 " + script + " " + dir + "/dump/scenes.bson > " + dir + "/py.txt";
    ASSERT_EQ(std::system(command.c_str()), 0);
    const std::string printed = test::ReadTextFile(dir + "/py.txt");
    const auto first = OpenMemory(dir + "/a.db")->ListScenes().front().id;
    EXPECT_EQ(printed, "3 [0, 1, 2] " + first + "\n");
  } else {
    std::printf("python3-bson is not installed: the independent decoder check was skipped\n");
  }

  const auto imported = test::RunTool("percas", {"memory", "import", dir + "/b.db", dir + "/dump"});
  ASSERT_EQ(imported.exit_code, 0) << imported.err;
  const auto a = OpenMemory(dir + "/a.db");
  const auto b = OpenMemory(dir + "/b.db");
  const auto listed = a->ListScenes();
  ASSERT_EQ(b->ListScenes().size(), 3u);
  for (const auto& s : listed) EXPECT_EQ(a->LoadSceneDocument(s.id), b->LoadSceneDocument(s.id)) << s.id;

  const auto show = test::RunTool("percas", {"memory", "show", dir + "/b.db", listed[1].id});
  EXPECT_EQ(show.exit_code, 0);
  EXPECT_NE(show.out.find("\"format\" : \"percas.scene\""), std::string::npos);
  const auto missing = test::RunTool("percas", {"memory", "show", dir + "/b.db", "000000000000000000000000"});
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.err.find("no scene 000000000000000000000000"), std::string::npos) << missing.err;
  // Importing twice is refused by the scene ids, not silently duplicated.
  const auto twice = test::RunTool("percas", {"memory", "import", dir + "/b.db", dir + "/dump"});
  EXPECT_NE(twice.exit_code, 0);
  EXPECT_NE(twice.err.find("UNIQUE constraint failed: scenes.id"), std::string::npos) << twice.err;
  EXPECT_EQ(b->Stats().scenes, 3);
}

}  // namespace
}  // namespace percas

namespace percas {
namespace {

// Stored frames read back and re-analysed: the new annotations land as a
// layer of the same scene, and a time range selects the scenes.
TEST(MemoryReplay, ReanalysedScenesGetLayersNotCopies) {
  const std::string dir = test::TempDir("memory_replay");
  ASSERT_EQ(test::RunTool("percas", {"synth", "--out", dir + "/scene", "-n", "3", "--width", "160", "--height",
                                     "120", "--seed", "97", "--no-flat"}).exit_code, 0);
  const std::string db = dir + "/mem.db";
  ASSERT_EQ(test::RunTool("percas", {"run", test::SourceDir() + "/pipelines/tabletop.yaml", "--input",
                                     dir + "/scene/pcd", "--memory", db, "-q", "-o", dir + "/first.jsonl"}).exit_code, 0);
  const auto registry = test::RegistryWithTestPlugins();
  const auto before = OpenMemory(db)->ListScenes();
  ASSERT_EQ(before.size(), 3u);
  EXPECT_GT(before[0].hypotheses + before[1].hypotheses + before[2].hypotheses, 3);
  std::vector<std::size_t> hypotheses;
  for (const auto& s : before) hypotheses.push_back(LoadScene(*OpenMemory(db), s.id, *registry).cas.hypotheses().size());
  // Normals are a derived view: stored only when the run asks for them.
  EXPECT_FALSE(LoadScene(*OpenMemory(db), before[0].id, *registry).cas.cloud()->has_normals());
  const std::string kept = dir + "/kept.db";
  ASSERT_EQ(test::RunTool("percas", {"run", test::SourceDir() + "/pipelines/tabletop.yaml", "--input",
                                     dir + "/scene/pcd", "--memory", kept, "--memory-store", "normals", "-q", "-n",
                                     "1", "-o", dir + "/kept.jsonl"}).exit_code, 0);
  const auto kept_memory = OpenMemory(kept);
  const Cas with_normals = LoadScene(*kept_memory, kept_memory->ListScenes().at(0).id, *registry).cas;
  ASSERT_TRUE(with_normals.cloud()->has_normals());
  EXPECT_GT(with_normals.cloud()->CountValid(), 10000u);
  EXPECT_NEAR(with_normals.cloud()->normals()[80 * 160 + 80].norm(), 1.0f, 1e-3f);

  const auto replay = test::RunTool("percas", {"run", test::SourceDir() + "/pipelines/replay_esf.yaml", "--input",
                                               "sqlite:" + db, "--memory", "sqlite:" + db, "-q", "-o",
                                               dir + "/replay.jsonl"});
  ASSERT_EQ(replay.exit_code, 0) << replay.err;
  const auto memory = OpenMemory(db);
  const auto after = memory->ListScenes();
  ASSERT_EQ(after.size(), 3u);  // no new scenes
  for (std::size_t i = 0; i < after.size(); ++i) {
    EXPECT_EQ(memory->LoadSceneLayers(after[i].id).size(), 1u);
    const DecodedScene scene = LoadScene(*memory, after[i].id, *registry);
    ASSERT_EQ(scene.cas.hypotheses().size(), hypotheses[i]);
    for (const auto& h : scene.cas.hypotheses()) {
      const auto descriptors = h.Select<GlobalDescriptor>();
      if (h.indices().size() < 20) continue;
      ASSERT_EQ(descriptors.size(), 2u) << after[i].id << " " << h.id();
      EXPECT_EQ(descriptors[0]->method, GlobalDescriptorMethod::kVfh);  // stored by the first run
      EXPECT_EQ(descriptors[1]->method, GlobalDescriptorMethod::kEsf);  // added by the replay
    }
  }
  // The layers travel with an export.
  const auto exported = test::RunTool("percas", {"memory", "export", db, dir + "/dump"});
  EXPECT_NE(exported.out.find("scene_layers.bson: 3 documents"), std::string::npos) << exported.out;
  ASSERT_EQ(test::RunTool("percas", {"memory", "import", dir + "/copy.db", dir + "/dump"}).exit_code, 0);
  const auto copy = OpenMemory(dir + "/copy.db");
  for (const auto& s : after) {
    const DecodedScene original = LoadScene(*memory, s.id, *registry);
    const DecodedScene copied = LoadScene(*copy, s.id, *registry);
    ASSERT_EQ(copied.cas.hypotheses().size(), original.cas.hypotheses().size());
    for (std::size_t h = 0; h < original.cas.hypotheses().size(); ++h) {
      EXPECT_EQ(copied.cas.hypotheses()[h].annotations().size(), original.cas.hypotheses()[h].annotations().size());
    }
  }

  // A time range: from the second scene's time on, two frames replay.
  const auto ranged = test::RunTool("percas", {"run", test::SourceDir() + "/pipelines/replay_esf.yaml", "--input",
                                               "sqlite:" + db, "--from", std::to_string(after[1].time_ns), "-o",
                                               dir + "/ranged.jsonl"});
  ASSERT_EQ(ranged.exit_code, 0) << ranged.err;
  EXPECT_NE(ranged.err.find("2 frames processed"), std::string::npos) << ranged.err;
  const auto bad = test::RunTool("percas", {"run", test::SourceDir() + "/pipelines/replay_esf.yaml", "--input",
                                            "sqlite:" + db, "--from", "yesterday"});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--from 'yesterday': expected ISO 8601 UTC or ns since the epoch"), std::string::npos)
      << bad.err;
}

}  // namespace
}  // namespace percas
