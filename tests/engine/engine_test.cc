#include <gtest/gtest.h>

#include <filesystem>

#include "percas/engine.h"
#include "percas/error.h"
#include "percas/io/pcd_io.h"
#include "percas/io/pcd_source.h"
#include "percas/memory/perceptual_memory.h"
#include "percas/types/feature_json.h"
#include "percas/pipeline/pipeline_loader.h"
#include "support/test_support.h"

namespace percas {
namespace {

class EngineTest : public ::testing::Test {
 protected:
  void SetUp() override { registry_ = test::RegistryWithTestPlugins(); }

  PipelineConfig Pipeline(const std::string& steps) {
    return ParsePipeline("source: {type: pcd}\nsteps:\n" + steps, "e.yaml", *registry_);
  }
  std::vector<std::string> MarkerSteps(const Cas& cas) {
    std::vector<std::string> steps;
    for (const auto& a : cas.scene_annotations()) steps.push_back(a.annotator);
    return steps;
  }

  std::unique_ptr<Registry> registry_;
};

TEST_F(EngineTest, StepsRunInOrderWithTimingAndProducer) {
  Engine engine(Pipeline("  - {annotator: Recorder, name: first}\n  - {annotator: Recorder, name: second}\n"),
                *registry_);
  Cas cas = test::MakeCas(test::MakePlaneCloud(4, 4, 1.f));
  const FrameResult result = engine.Process(cas);
  EXPECT_FALSE(result.dropped);
  EXPECT_TRUE(result.failures.empty());
  ASSERT_EQ(result.timings.size(), 2u);
  EXPECT_EQ(result.timings[0].step, "first");
  EXPECT_EQ(result.timings[1].step, "second");
  EXPECT_GE(result.total_ms, result.timings[0].ms + result.timings[1].ms);
  EXPECT_EQ(MarkerSteps(cas), (std::vector<std::string>{"first", "second"}));
  EXPECT_TRUE(cas.producer().empty());
}

TEST_F(EngineTest, ExceptionIsReportedWithStepAndFrameAndTheRunGoesOn) {
  Engine engine(Pipeline("  - {annotator: Thrower, params: {throw_on_frame: 3}}\n  - {annotator: Recorder}\n"),
                *registry_);
  Cas cas = test::MakeCas(test::MakePlaneCloud(4, 4, 1.f), 3, "frames/3.pcd");
  const FrameResult result = engine.Process(cas);
  ASSERT_EQ(result.failures.size(), 1u);
  EXPECT_EQ(result.failures[0].message,
            "step 'Thrower' (Thrower) failed on frame 3 (frames/3.pcd): exception in Process: boom on purpose");
  EXPECT_FALSE(result.stop);
  EXPECT_FALSE(result.dropped);
  EXPECT_EQ(MarkerSteps(cas), (std::vector<std::string>{"Recorder"}));  // continue: later steps ran
}

TEST_F(EngineTest, OnErrorDropFrameSkipsTheRestOfTheFrame) {
  Engine engine(Pipeline("  - {annotator: Thrower, on_error: drop_frame, params: {mode: error}}\n"
                         "  - {annotator: Recorder}\n"),
                *registry_);
  Cas cas = test::MakeCas(test::MakePlaneCloud(4, 4, 1.f));
  const FrameResult result = engine.Process(cas);
  EXPECT_TRUE(result.dropped);
  EXPECT_EQ(result.dropped_by, "Thrower");
  EXPECT_EQ(result.drop_reason, "refused on purpose");
  EXPECT_TRUE(MarkerSteps(cas).empty());
  EXPECT_EQ(result.timings.size(), 1u);
}

TEST_F(EngineTest, OnErrorStopEndsTheRun) {
  Engine engine(Pipeline("  - {annotator: Thrower, on_error: stop, params: {throw_on_frame: 1}}\n"),
                *registry_);
  const auto dir = test::TempDir("engine_stop");
  for (int i = 0; i < 4; ++i) {
    WritePcd(dir + "/f" + std::to_string(i) + ".pcd", test::MakePlaneCloud(4, 3, 1.f), PcdEncoding::kBinary);
  }
  PcdSource source({dir});
  std::vector<std::uint64_t> seen;
  const RunSummary summary = RunPipeline(
      engine, source, RunOptions{}, [&](const Cas& cas, const FrameResult&) { seen.push_back(cas.frame_index()); },
      nullptr);
  EXPECT_TRUE(summary.stopped);
  EXPECT_EQ(seen, (std::vector<std::uint64_t>{0, 1}));
  EXPECT_NE(summary.stop_reason.find("boom on purpose"), std::string::npos);
}

TEST_F(EngineTest, AnnotatorCanDropAFrameCleanly) {
  Engine engine(Pipeline("  - {annotator: Thrower, params: {mode: drop}}\n  - {annotator: Recorder}\n"),
                *registry_);
  Cas cas = test::MakeCas(test::MakePlaneCloud(4, 4, 1.f));
  const FrameResult result = engine.Process(cas);
  EXPECT_TRUE(result.dropped);
  EXPECT_TRUE(result.failures.empty());  // a drop is not a failure
  EXPECT_EQ(result.drop_reason, "dropped on purpose");
}

TEST_F(EngineTest, OpenFailureNamesTheStep) {
  try {
    Engine engine(Pipeline("  - {annotator: Thrower, name: camera, params: {fail_open: true}}\n"), *registry_);
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(),
                 "e.yaml: step 'camera' (Thrower) failed to open: exception in Open: cannot open the device");
  }
}

TEST_F(EngineTest, BrokenFrameIsReportedAndTheNextOneIsProcessed) {
  const auto dir = test::TempDir("engine_broken");
  WritePcd(dir + "/a1.pcd", test::MakePlaneCloud(4, 3, 1.f), PcdEncoding::kBinary);
  test::WriteTextFile(dir + "/a2.pcd", "this is not a point cloud\n");
  WritePcd(dir + "/a10.pcd", test::MakePlaneCloud(4, 3, 2.f), PcdEncoding::kAscii);
  PcdSource source({dir});
  Engine engine(Pipeline("  - {annotator: PointCounter}\n"), *registry_);
  std::vector<std::string> processed;
  std::vector<std::string> errors;
  const RunSummary summary = RunPipeline(
      engine, source, RunOptions{},
      [&](const Cas& cas, const FrameResult&) {
        processed.push_back(std::filesystem::path(cas.source()).filename().string());
      },
      [&](std::size_t index, const std::string& message) {
        errors.push_back(std::to_string(index) + ": " + message);
      });
  EXPECT_EQ(processed, (std::vector<std::string>{"a1.pcd", "a10.pcd"}));  // natural order
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].rfind("1: " + dir + "/a2.pcd: ", 0), 0u) << errors[0];
  EXPECT_EQ(summary.read_errors, 1u);
  EXPECT_EQ(summary.frames_processed, 2u);
  EXPECT_FALSE(summary.stopped);

  RunOptions stop;
  stop.stop_on_read_error = true;
  Engine engine2(Pipeline("  - {annotator: PointCounter}\n"), *registry_);
  const RunSummary stopped = RunPipeline(engine2, source, stop, nullptr, nullptr);
  EXPECT_TRUE(stopped.stopped);
  EXPECT_EQ(stopped.frames_processed, 1u);
}

TEST_F(EngineTest, LimitBoundsTheFramesRead) {
  const auto dir = test::TempDir("engine_limit");
  for (int i = 0; i < 5; ++i) {
    WritePcd(dir + "/f" + std::to_string(i) + ".pcd", test::MakePlaneCloud(2, 2, 1.f), PcdEncoding::kBinary);
  }
  PcdSource source({dir});
  Engine engine(Pipeline("  - {annotator: Recorder}\n"), *registry_);
  RunOptions options;
  options.limit = 3;
  const RunSummary summary = RunPipeline(engine, source, options, nullptr, nullptr);
  EXPECT_EQ(summary.frames_processed, 3u);
}

// In tests (PERCAS_CHECK_CONTRACTS=1) every step is held to its contract:
// an undeclared write is a failure naming the step and what it wrote.
TEST_F(EngineTest, AnUndeclaredWriteIsAFailureNamingIt) {
  Engine engine(Pipeline("  - {annotator: UndeclaredWriter, name: sneaky}\n  - {annotator: Recorder}\n"), *registry_);
  EXPECT_TRUE(engine.check_contracts());
  Cas cas = test::MakeCas(test::MakePlaneCloud(2, 2, 1.f), 4, "f.pcd");
  const FrameResult result = engine.Process(cas);
  ASSERT_EQ(result.failures.size(), 1u);
  EXPECT_EQ(result.failures[0].message,
            "step 'sneaky' (UndeclaredWriter) broke its contract on frame 4 (f.pcd): it wrote test.Marker, which "
            "its contract does not declare");
  EXPECT_EQ(MarkerSteps(cas), (std::vector<std::string>{"sneaky", "Recorder"}));  // the frame goes on
  engine.set_check_contracts(false);
  Cas again = test::MakeCas(test::MakePlaneCloud(2, 2, 1.f));
  EXPECT_TRUE(engine.Process(again).failures.empty());
}

// Typed reads and view accesses alike.
TEST_F(EngineTest, AnUndeclaredReadIsAFailureNamingIt) {
  const std::pair<const char*, const char*> cases[] = {
      {"  - {annotator: Recorder}\n  - {annotator: UndeclaredReader, name: peeker}\n", "test.Marker"},
      {"  - {annotator: UndeclaredReader, name: peeker, params: {view: true}}\n", "the camera_pose view"}};
  for (const auto& [steps, what] : cases) {
    Engine engine(Pipeline(steps), *registry_);
    Cas cas = test::MakeCas(test::MakePlaneCloud(2, 2, 1.f), 2, "f.pcd");
    const FrameResult result = engine.Process(cas);
    ASSERT_EQ(result.failures.size(), 1u) << what;
    EXPECT_EQ(result.failures[0].message, std::string("step 'peeker' (UndeclaredReader) broke its contract on frame 2 "
                                                      "(f.pcd): it read ") +
                                              what + ", which its contract does not declare");
  }
}

// A step gets the services it declares and nothing else.
TEST_F(EngineTest, StepsAreLentOnlyTheServicesTheyDeclare) {
  auto memory = OpenMemory(test::TempDir("engine_services") + "/mem.db");
  Services services;
  services.memory = memory.get();
  services.clock_ns = [] { return std::int64_t{42}; };
  Engine engine(Pipeline("  - {annotator: ServiceProbe}\n"), *registry_, services);
  Cas cas = test::MakeCas(test::MakePlaneCloud(2, 2, 1.f));
  ASSERT_TRUE(engine.Process(cas).failures.empty());
  ASSERT_EQ(cas.scene_annotations().size(), 1u);
  // The marker's type lives in the test plugin: read it through its visitor.
  EXPECT_NE(FeaturesToJson(*cas.scene_annotations()[0].value).find("clock=42 memory=0"), std::string::npos)
      << FeaturesToJson(*cas.scene_annotations()[0].value);  // declares the clock, not the memory
}

}  // namespace
}  // namespace percas
