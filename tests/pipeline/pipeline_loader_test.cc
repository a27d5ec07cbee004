#include <gtest/gtest.h>

#include <filesystem>

#include "percas/error.h"
#include "percas/pipeline/pipeline_loader.h"
#include "support/test_support.h"

namespace percas {
namespace {

class PipelineLoader : public ::testing::Test {
 protected:
  void SetUp() override { registry_ = test::MinimalTestRegistry(); }

  // The message ParsePipeline throws for `yaml`, or "(valid)".
  std::string ErrorOf(const std::string& yaml, const std::vector<std::string>& overrides = {}) {
    try {
      ParsePipeline(yaml, "p.yaml", *registry_, overrides);
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "(valid)";
  }

  std::unique_ptr<Registry> registry_;
};

constexpr const char* kValid = R"(name: demo
description: a test
source:
  type: pcd
  path: frames/
  on_error: stop
steps:
  - annotator: PointCounter
    name: counter
    on_error: drop_frame
    params:
      min_depth: 0.5
      max_depth: 4
  - annotator: Recorder
    params: {label: hello, weights: [0.1, 1], tags: [a, b], enabled: false}
)";

TEST_F(PipelineLoader, ValidDescriptorIsLoadedWithTypedValues) {
  const auto config = ParsePipeline(kValid, "p.yaml", *registry_);
  EXPECT_EQ(config.name, "demo");
  EXPECT_EQ(config.source.type, "pcd");
  EXPECT_EQ(config.source.path, "frames/");
  EXPECT_TRUE(config.source.stop_on_error);
  ASSERT_EQ(config.steps.size(), 2u);
  EXPECT_EQ(config.steps[0].name, "counter");
  EXPECT_EQ(config.steps[0].on_error, OnError::kDropFrame);
  EXPECT_EQ(std::get<double>(config.steps[0].params.at("min_depth")), 0.5);
  EXPECT_EQ(std::get<double>(config.steps[0].params.at("max_depth")), 4.0);  // int text, double param
  EXPECT_EQ(config.steps[0].params.count("min_valid_fraction"), 0u);  // not given: default applies
  EXPECT_EQ(config.steps[1].name, "Recorder");  // defaults to the annotator name
  EXPECT_EQ(std::get<std::string>(config.steps[1].params.at("label")), "hello");
  EXPECT_EQ(std::get<std::vector<double>>(config.steps[1].params.at("weights")),
            (std::vector<double>{0.1, 1.0}));
  EXPECT_EQ(std::get<std::vector<std::string>>(config.steps[1].params.at("tags")),
            (std::vector<std::string>{"a", "b"}));
  EXPECT_FALSE(std::get<bool>(config.steps[1].params.at("enabled")));
  EXPECT_EQ(config.steps[1].location.ToString(), "p.yaml:14:5");
}

TEST_F(PipelineLoader, UnknownKeysAreErrorsWithLineAndKey) {
  EXPECT_EQ(ErrorOf("source: {type: pcd}\nsteps: [{annotator: Recorder}]\nstpes: []\n"),
            "p.yaml:3:1: stpes: unknown key 'stpes' (allowed: description, memory, name, source, steps)");
  EXPECT_EQ(ErrorOf("source: {type: pcd}\nsteps:\n  - annotator: Recorder\n    parms: {}\n"),
            "p.yaml:4:5: steps[0].parms: unknown key 'parms' (allowed: annotator, name, on_error, params)");
  EXPECT_EQ(ErrorOf("source: {type: pcd, pth: x}\nsteps: [{annotator: Recorder}]\n"),
            "p.yaml:1:21: source.pth: unknown key 'pth' (allowed: on_error, path, type)");
}

TEST_F(PipelineLoader, MemoryIsAUriOrAMappingWithTheDerivedViewsToStore) {
  const std::string tail = "source: {type: pcd}\nsteps: [{annotator: Recorder}]\n";
  const auto plain = ParsePipeline("memory: sqlite:m.db\n" + tail, "p.yaml", *registry_);
  EXPECT_EQ(plain.memory, "sqlite:m.db");
  EXPECT_FALSE(plain.memory_store_normals);
  const auto mapped = ParsePipeline("memory: {uri: sqlite:m.db, store: [normals]}\n" + tail, "p.yaml", *registry_);
  EXPECT_EQ(mapped.memory, "sqlite:m.db");
  EXPECT_TRUE(mapped.memory_store_normals);
  EXPECT_FALSE(mapped.memory_store_labels);
  EXPECT_EQ(ErrorOf("memory: {uri: sqlite:m.db, store: [normals, color]}\n" + tail),
            "p.yaml:1:45: memory.store: 'color' is not a derived view (normals, labels); the sensor's views are "
            "always stored");
  EXPECT_EQ(ErrorOf("memory: {url: sqlite:m.db}\n" + tail),
            "p.yaml:1:10: memory.url: unknown key 'url' (allowed: store, uri)");
  EXPECT_EQ(ErrorOf("memory: {store: [labels]}\n" + tail), "p.yaml:1:9: memory: missing key 'uri' (e.g. sqlite:memory.db)");
}

TEST_F(PipelineLoader, UnknownAnnotatorListsCloseNames) {
  EXPECT_EQ(ErrorOf("source: {type: pcd}\nsteps:\n  - annotator: PointCountr\n"),
            "p.yaml:3:16: steps[0].annotator: unknown annotator 'PointCountr'; did you mean PointCounter?");
}

TEST_F(PipelineLoader, ParametersAreCheckedAgainstTheirDeclaration) {
  const std::string head = "source: {type: pcd}\nsteps:\n  - annotator: PointCounter\n    params:\n";
  EXPECT_EQ(ErrorOf(head + "      min_dept: 1\n"),
            "p.yaml:5:7: steps[0].params.min_dept: annotator PointCounter has no parameter 'min_dept' "
            "(it has: min_depth, max_depth, min_valid_fraction)");
  EXPECT_EQ(ErrorOf(head + "      min_depth: near\n"),
            "p.yaml:5:18: steps[0].params.min_depth: expected a number, got 'near'");
  EXPECT_EQ(ErrorOf(head + "      min_depth: \"0.5\"\n"),  // quoted: a string, not a number
            "p.yaml:5:18: steps[0].params.min_depth: expected a number, got '0.5'");
  EXPECT_EQ(ErrorOf(head + "      min_valid_fraction: 1.5\n"),
            "p.yaml:5:27: steps[0].params.min_valid_fraction: is 1.5, above the maximum 1");
  EXPECT_EQ(ErrorOf(head + "      min_depth:\n"),
            "p.yaml:5:7: steps[0].params.min_depth: has no value (expected double)");
  EXPECT_EQ(ErrorOf(head + "      max_depth: [1, 2]\n"),
            "p.yaml:5:18: steps[0].params.max_depth: expected a number, got a list");
  const std::string thrower = "source: {type: pcd}\nsteps:\n  - annotator: Thrower\n    params:\n";
  EXPECT_EQ(ErrorOf(thrower + "      throw_on_frame: 2.5\n"),
            "p.yaml:5:23: steps[0].params.throw_on_frame: expected an integer, got '2.5'");
  EXPECT_EQ(ErrorOf(thrower + "      fail_open: yes\n"),
            "p.yaml:5:18: steps[0].params.fail_open: expected true or false, got 'yes'");
  EXPECT_EQ(ErrorOf(thrower + "      mode: explode\n"),
            "p.yaml:5:13: steps[0].params.mode: is 'explode', not one of: throw, error, drop, non_std");
  EXPECT_EQ(ErrorOf("source: {type: pcd}\nsteps:\n  - annotator: Recorder\n    params: {weights: [0.5, 2]}\n"),
            "p.yaml:4:23: steps[0].params.weights: element 1 is 2, above the maximum 1");
}

TEST_F(PipelineLoader, StructureErrors) {
  EXPECT_EQ(ErrorOf(""), "p.yaml: the file is empty");
  EXPECT_EQ(ErrorOf("steps: [{annotator: Recorder}]\n"),
            "p.yaml:1:1: missing key 'source' (a mapping with type: pcd or rgbd)");
  EXPECT_EQ(ErrorOf("source: {type: kinect}\nsteps: [{annotator: Recorder}]\n"),
            "p.yaml:1:16: source.type: 'kinect' is not a frame source (pcd, rgbd, memory)");
  EXPECT_EQ(ErrorOf("source: {type: pcd}\nsteps: []\n"),
            "p.yaml:2:8: steps: expected a non-empty list of steps, got a list");
  EXPECT_EQ(ErrorOf("source: {type: pcd}\nsteps:\n  - annotator: Recorder\n  - annotator: Recorder\n"),
            "p.yaml:4:5: steps[1].name: step name 'Recorder' is used twice; give one step a distinct 'name'");
  EXPECT_EQ(ErrorOf("source: {type: pcd}\nsteps:\n  - annotator: Recorder\n    on_error: ignore\n"),
            "p.yaml:4:15: steps[0].on_error: 'ignore' is not one of continue, drop_frame, stop");
  EXPECT_EQ(ErrorOf("source: {type: pcd}\nsteps: [\n"),
            "p.yaml:3:1: YAML syntax error: end of sequence flow not found");
}

TEST_F(PipelineLoader, InputsMustBeProducedBySourceOrAnEarlierStep) {
  EXPECT_EQ(ErrorOf("source: {type: pcd}\nsteps:\n  - annotator: NeedsNormals\n"),
            "p.yaml:3:5: steps[0] ('NeedsNormals', NeedsNormals) reads the view 'normals', which "
            "neither the pcd source nor an earlier step provides (written by: MakesNormals)");
  EXPECT_EQ(ErrorOf("source: {type: pcd}\nsteps:\n  - annotator: MakesNormals\n  - annotator: NeedsNormals\n"),
            "(valid)");
  EXPECT_EQ(ErrorOf("source: {type: rgbd}\nsteps:\n  - annotator: NeedsMarker\n  - annotator: Recorder\n"),
            "p.yaml:3:5: steps[0] ('NeedsMarker', NeedsMarker) reads 'test.Marker', which no earlier "
            "step writes (written by: Recorder, Thrower)");
  EXPECT_EQ(ErrorOf("source: {type: rgbd}\nsteps:\n  - annotator: Recorder\n  - annotator: NeedsMarker\n"),
            "(valid)");
}

TEST_F(PipelineLoader, OverridesAreValidatedLikeTheFile) {
  const auto config = ParsePipeline(kValid, "p.yaml", *registry_, {"counter.min_depth=1.25"});
  EXPECT_EQ(std::get<double>(config.steps[0].params.at("min_depth")), 1.25);
  EXPECT_EQ(ErrorOf(kValid, {"counter.min_depth=abc"}),
            "--set counter.min_depth=abc: expected a number, got 'abc'");
  EXPECT_EQ(ErrorOf(kValid, {"counter.min_valid_fraction=3"}),
            "--set counter.min_valid_fraction=3: is 3, above the maximum 1");
  EXPECT_EQ(ErrorOf(kValid, {"countr.min_depth=1"}),
            "--set countr.min_depth=1: pipeline p.yaml has no step 'countr' (steps: counter, Recorder)");
  EXPECT_EQ(ErrorOf(kValid, {"counter.depth=1"}),
            "--set counter.depth=1: annotator PointCounter has no parameter 'depth' (it has: "
            "min_depth, max_depth, min_valid_fraction)");
  EXPECT_EQ(ErrorOf(kValid, {"min_depth=1"}), "--set min_depth=1: expected STEP.PARAM=VALUE");
}

TEST_F(PipelineLoader, MissingFileIsNamed) {
  try {
    LoadPipeline("/no/such/pipeline.yaml", *registry_);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "/no/such/pipeline.yaml: cannot open the pipeline descriptor");
  }
}

TEST_F(PipelineLoader, EveryShippedPipelineValidates) {
  Registry shipped;
  shipped.LoadDefaultPlugins();
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(test::SourceDir() + "/pipelines")) {
    if (entry.path().extension() != ".yaml") continue;
    ++count;
    EXPECT_NO_THROW(LoadPipeline(entry.path().string(), shipped)) << entry.path();
  }
  EXPECT_GE(count, 4);
}

TEST_F(PipelineLoader, ParseParamsForTheTestingHarness) {
  const auto& d = registry_->GetAnnotator("PointCounter").description;
  const auto params = ParseParams(d, "{max_depth: 2}", "params");
  EXPECT_EQ(std::get<double>(params.at("max_depth")), 2.0);
  EXPECT_THROW(ParseParams(d, "{max_depth: -2}", "params"), ConfigError);
}

}  // namespace
}  // namespace percas
