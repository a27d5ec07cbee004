#include <gtest/gtest.h>

#include <filesystem>

#include "percas/error.h"
#include "percas/io/frame_source.h"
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
  EXPECT_EQ(config.source.type, SourceKind::kPcd);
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
            "p.yaml:3:1: stpes: unknown key 'stpes' (allowed: description, extends, memory, name, source, steps)");
  EXPECT_EQ(ErrorOf("source: {type: pcd}\nsteps:\n  - annotator: Recorder\n    parms: {}\n"),
            "p.yaml:4:5: steps[0].parms: unknown key 'parms' (allowed: annotator, async, name, on_error, params, "
            "priority, trigger)");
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
  EXPECT_EQ(ErrorOf("steps: [{annotator: Recorder}]\n---\nsteps: [{annotator: Thrower}]\n"),
            "p.yaml:2: a second YAML document starts here; a descriptor is one document (remove the '---', or "
            "check the indentation of the lines before)");
  // yaml-cpp's LoadAll never returns on this text (it builds nodes until
  // memory runs out; found by fuzz/pipeline_fuzz.cc): the descriptor is
  // refused after a bounded number of parser events.
  EXPECT_EQ(ErrorOf("- a\n, b\nc: d\n"),
            "p.yaml:2: a second YAML document starts here; a descriptor is one document (remove the '---', or "
            "check the indentation of the lines before)");
  EXPECT_EQ(ErrorOf("memory: ftp://robot:pw@host/mem\nsteps: [{annotator: Recorder}]\n"),
            "p.yaml:1:9: memory: 'ftp://robot:***@host/mem' has the unknown scheme 'ftp' (expected sqlite:PATH, a "
            "file path or mongodb://HOST:PORT/DB)");
  EXPECT_EQ(ErrorOf("source: {type: pcd}\nsource: {type: rgbd}\nsteps: [{annotator: Recorder}]\n"),
            "p.yaml:2:1: source: key 'source' is given twice");
  EXPECT_EQ(ErrorOf("source: {type: pcd}\nsteps:\n  - annotator: PointCounter\n    params: {min_depth: 1, min_depth: 2}\n"),
            "p.yaml:4:28: steps[0].params.min_depth: parameter 'min_depth' is given twice");
  // Keys that are lists or mappings (found by fuzz/pipeline_fuzz.cc) were
  // yaml-cpp's bare "bad conversion".
  EXPECT_EQ(ErrorOf("[source]: {type: pcd}\nsteps: [{annotator: Recorder}]\n"),
            "p.yaml:1:1: a key must be a name, got a list");
  EXPECT_EQ(ErrorOf("steps:\n  - annotator: PointCounter\n    params: {{min_depth: 1}: 2}\n"),
            "p.yaml:3:14: steps[0].params: a parameter name must be a name, got a mapping");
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
            "step writes (written by: Recorder, ServiceProbe, Thrower)");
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
    EXPECT_EQ(std::string(e.what()).rfind("/no/such/pipeline.yaml: cannot open the pipeline descriptor", 0), 0u)
        << e.what();
  }
}

// Without a source type the input decides; the contract check then allows
// only what every frame source gives.
TEST_F(PipelineLoader, WithoutASourceTypeTheInputDecides) {
  const auto config = ParsePipeline("steps: [{annotator: PointCounter}]\n", "p.yaml", *registry_);
  EXPECT_EQ(config.source.type, SourceKind::kAuto);
  EXPECT_EQ(ErrorOf("steps:\n  - annotator: NeedsNormals\n"),
            "p.yaml:2:5: steps[0] ('NeedsNormals', NeedsNormals) reads the view 'normals', which neither the "
            "source (its type follows the input; pin source.type for rgbd views) nor an earlier step provides "
            "(written by: MakesNormals)");
  const std::string dir = test::TempDir("source_detect");
  std::filesystem::create_directories(dir + "/rgbd/rgb");
  std::filesystem::create_directories(dir + "/rgbd/depth");
  EXPECT_EQ(DetectSourceKind({dir + "/rgbd"}), SourceKind::kRgbd);
  EXPECT_EQ(DetectSourceKind({dir}), SourceKind::kPcd);
  EXPECT_EQ(DetectSourceKind({dir + "/rgbd", dir}), SourceKind::kPcd);
}

class ExtendedPipeline : public PipelineLoader {
 protected:
  void SetUp() override {
    PipelineLoader::SetUp();
    dir_ = test::TempDir("extends");
    test::WriteTextFile(dir_ + "/base.yaml", kValid);
  }
  std::string Write(const std::string& name, const std::string& text) {
    test::WriteTextFile(dir_ + "/" + name, text);
    return dir_ + "/" + name;
  }
  std::string LoadError(const std::string& path) {
    try {
      LoadPipeline(path, *registry_);
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "(valid)";
  }
  std::string dir_;
};

TEST_F(ExtendedPipeline, ChangesRemovesAndAddsStepsOfItsBase) {
  const auto path = Write("child.yaml", R"(extends: base.yaml
name: child
steps:
  - name: counter
    params: {max_depth: 6}
  - name: Recorder
    remove: true
  - annotator: MakesNormals
    name: normals
    before: counter
  - annotator: NeedsNormals
    after: counter
)");
  const auto config = LoadPipeline(path, *registry_);
  EXPECT_EQ(config.name, "child");
  EXPECT_EQ(config.description, "a test");  // inherited
  EXPECT_EQ(config.source.type, SourceKind::kPcd);
  EXPECT_EQ(config.source.path, "frames/");
  ASSERT_EQ(config.steps.size(), 3u);
  EXPECT_EQ(config.steps[0].name, "normals");
  EXPECT_EQ(config.steps[1].name, "counter");
  EXPECT_EQ(config.steps[2].name, "NeedsNormals");
  // Parameters merge key by key: the base's min_depth stays, max_depth changes.
  EXPECT_EQ(std::get<double>(config.steps[1].params.at("min_depth")), 0.5);
  EXPECT_EQ(std::get<double>(config.steps[1].params.at("max_depth")), 6.0);
  EXPECT_EQ(config.steps[1].on_error, OnError::kDropFrame);
  // A source given by the child replaces the base's.
  const auto pinned = Write("pinned.yaml", "extends: base.yaml\nsource: {type: rgbd}\n");
  EXPECT_EQ(LoadPipeline(pinned, *registry_).source.type, SourceKind::kRgbd);
  EXPECT_EQ(LoadPipeline(pinned, *registry_).steps.size(), 2u);
}

TEST_F(ExtendedPipeline, EditsAreCheckedAsStrictlyAsSteps) {
  EXPECT_EQ(LoadError(Write("a.yaml", "extends: base.yaml\nsteps:\n  - name: countr\n    params: {max_depth: 6}\n")),
            dir_ + "/a.yaml:3:5: steps[0]: the base pipeline has no step 'countr' (its steps: counter, Recorder); "
                   "a new step needs 'annotator'");
  EXPECT_EQ(LoadError(Write("b.yaml", "extends: base.yaml\nsteps:\n  - name: counter\n    params: {max_dept: 6}\n")),
            dir_ + "/b.yaml:4:14: steps[0].params.max_dept: annotator PointCounter has no parameter 'max_dept' "
                   "(it has: min_depth, max_depth, min_valid_fraction)");
  EXPECT_EQ(LoadError(Write("c.yaml", "extends: base.yaml\nsteps:\n  - {annotator: Thrower, after: nowhere}\n")),
            dir_ + "/c.yaml:3:33: steps[0].after: the base pipeline has no step 'nowhere' (its steps: counter, "
                   "Recorder)");
  EXPECT_EQ(LoadError(Write("d.yaml", "extends: base.yaml\nsteps:\n  - {name: counter, annotator: Recorder}\n")),
            dir_ + "/d.yaml:3:32: steps[0].annotator: step 'counter' of the base pipeline runs PointCounter, not "
                   "Recorder (give the new step another name)");
  EXPECT_EQ(LoadError(Write("e.yaml", "extends: missing.yaml\n")).rfind(
                dir_ + "/e.yaml:1:10: extends: no pipeline 'missing.yaml' beside this file", 0),
            0u);
  Write("loop_a.yaml", "extends: loop_b.yaml\n");
  EXPECT_NE(LoadError(Write("loop_b.yaml", "extends: loop_a.yaml\n")).find("extends this file again (a cycle)"),
            std::string::npos);
  EXPECT_EQ(LoadError(Write("f.yaml", "extends: base.yaml\nsteps:\n  - {name: counter, remove: true}\n"
                                       "  - {name: Recorder, remove: true}\n")),
            dir_ + "/f.yaml:1:1: the pipeline has no steps left");
  // An error inside the base names the base file.
  Write("broken.yaml", "source: {type: pcd}\nsteps: [{annotator: Recordr}]\n");
  EXPECT_EQ(LoadError(Write("g.yaml", "extends: broken.yaml\n")).rfind(dir_ + "/broken.yaml:2:21: ", 0), 0u);
  // A base step that the child's edits leave without its input: the error
  // is at the base's step, but the child caused it, and is named first
  // (found by fuzz/pipeline_fuzz.cc, which removed tabletop's clusters).
  Write("chain.yaml", "source: {type: pcd}\nsteps:\n  - {annotator: MakesNormals, name: normals}\n"
                      "  - {annotator: NeedsNormals}\n");
  const std::string error = LoadError(Write("h.yaml", "extends: chain.yaml\nsteps:\n  - {name: normals, remove: true}\n"));
  EXPECT_EQ(error.rfind(dir_ + "/h.yaml: with its changes to the pipeline it extends: " + dir_ + "/chain.yaml:4:5: "
                                   "steps[0] ('NeedsNormals', NeedsNormals) reads",
                        0),
            0u)
      << error;
}

TEST_F(PipelineLoader, ShippedPipelinesAreFoundByName) {
  const std::string tabletop = ResolvePipeline("tabletop");
  ASSERT_FALSE(tabletop.empty());
  EXPECT_EQ(std::filesystem::path(tabletop).filename(), "tabletop.yaml");
  EXPECT_EQ(ResolvePipeline("tabletop.yaml"), tabletop);
  EXPECT_EQ(ResolvePipeline("no_such_pipeline"), "");
  EXPECT_EQ(ResolvePipeline("sub/tabletop"), "");  // names, not paths, are looked up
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
