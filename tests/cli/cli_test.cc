// End to end through the installed-style binaries: build/bin/percas.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <sstream>

#include "point_counter/point_counter.h"
#include "percas/io/pcd_io.h"
#include "percas/version.h"
#include "support/test_support.h"

namespace percas {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

class Cli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scene_ = new std::string(test::TempDir("cli_scene"));
    const auto made = test::RunTool(
        "percas", {"synth", "--out", *scene_, "--frames", "3", "--width", "160", "--height", "120"});
    ASSERT_EQ(made.exit_code, 0) << made.err;
  }
  static void TearDownTestSuite() { delete scene_; }

  static std::vector<json> Lines(const std::string& text) {
    std::vector<json> out;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) {
      if (!line.empty()) out.push_back(json::parse(line));
    }
    return out;
  }
  static std::string Pipeline(const std::string& name) { return test::SourceDir() + "/pipelines/" + name; }

  static std::string* scene_;
};
std::string* Cli::scene_ = nullptr;

TEST_F(Cli, RunWritesOneJsonLinePerFrameWithTheContractFields) {
  const auto out_file = test::TempDir("cli_run") + "/results.jsonl";
  const auto masks = test::TempDir("cli_masks");
  const auto r = test::RunTool("percas", {"run", Pipeline("default.yaml"), "--input", *scene_ + "/pcd",
                                          "--output", out_file, "--masks", masks});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("percas: 3 frames processed, 0 dropped, 0 unreadable, 0 step failures"),
            std::string::npos)
      << r.err;
  const auto lines = Lines(test::ReadTextFile(out_file));
  ASSERT_EQ(lines.size(), 3u);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const json& frame = lines[i];
    EXPECT_EQ(frame["frame"], i);
    const std::string source = frame["source"];
    EXPECT_EQ(fs::path(source).filename(), "scene_0000" + std::to_string(i) + ".pcd");
    EXPECT_TRUE(frame["stamp_ns"].is_number_integer());
    EXPECT_TRUE(frame["timing_ms"]["total"].is_number());
    EXPECT_TRUE(frame["timing_ms"]["counter"].is_number());
    EXPECT_EQ(frame["planes"], json::array());
    EXPECT_EQ(frame["objects"], json::array());  // nothing segments yet: no invented objects

    // The count in the output is what the algorithm computes on the same file.
    const auto expected = annotators::CountPoints(ReadPcd(source), 0.2, 8.0);
    const json& count = frame["annotations"]["example.PointCount"][0];
    EXPECT_EQ(count["annotator"], "counter");
    EXPECT_EQ(count["features"]["total"], 160 * 120);
    EXPECT_EQ(count["features"]["in_range"], expected.in_range);
    EXPECT_GT(expected.in_range, 160 * 120 / 2);  // a tabletop view: mostly measured
    EXPECT_LT(expected.in_range, 160 * 120);

    const cv::Mat mask = cv::imread(masks + "/scene_0000" + std::to_string(i) + ".png", cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(mask.empty());
    EXPECT_EQ(mask.type(), CV_16UC1);
    EXPECT_EQ(mask.cols, 160);
    EXPECT_EQ(cv::countNonZero(mask), 0);
  }
}

// Labelled pixels of one generated frame (truth: mask value -> colour) give
// a colour model that GraphCutColorSegmentation loads.
TEST_F(Cli, ColorModelLearnFitsLabelledPixelsIntoAModelTheAnnotatorLoads) {
  const json truth = json::parse(test::ReadTextFile(*scene_ + "/truth/scene_00000.json"));
  const std::string dir = test::TempDir("cli_colormodel");
  std::string labels;
  std::set<std::string> colours;
  for (const auto& o : truth["objects"]) {
    labels += std::to_string(o["label"].get<int>()) + ": " + o["color"].get<std::string>() + "\n";
    colours.insert(o["color"].get<std::string>());
  }
  test::WriteTextFile(dir + "/labels.yaml", labels);
  const std::string model = dir + "/model.yaml";
  const auto learned = test::RunTool("percas", {"colormodel", "learn", *scene_ + "/rgbd/rgb/scene_00000.png", "--masks",
                                                *scene_ + "/labels", "--labels", dir + "/labels.yaml", "-o", model,
                                                "--min-samples", "20"});
  ASSERT_EQ(learned.exit_code, 0) << learned.err;
  const std::string text = test::ReadTextFile(model);
  for (const auto& c : colours) EXPECT_NE(text.find("name: " + c), std::string::npos) << c << " missing in\n" << text;
  const auto run = test::RunTool("percas", {"run", Pipeline("tabletop.yaml"), "--input", *scene_ + "/pcd", "--set",
                                            "color_regions.model=" + model, "--limit", "1"});
  EXPECT_EQ(run.exit_code, 0) << run.err;

  test::WriteTextFile(dir + "/bad_labels.yaml", "101: red\nred: 102\n");
  const auto bad = test::RunTool("percas", {"colormodel", "learn", *scene_ + "/rgbd/rgb/scene_00000.png", "--masks",
                                            *scene_ + "/labels", "--labels", dir + "/bad_labels.yaml", "-o", model});
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("bad_labels.yaml:2:1: 'red' is not a mask value"), std::string::npos) << bad.err;
}

TEST_F(Cli, RgbdInputGivesTheSameCountsAsPcd) {
  const auto pcd = test::RunTool("percas", {"run", Pipeline("default.yaml"), "-i", *scene_ + "/pcd", "-q"});
  const auto rgbd = test::RunTool("percas", {"run", Pipeline("default_rgbd.yaml"), "-i", *scene_ + "/rgbd", "-q"});
  ASSERT_EQ(pcd.exit_code, 0) << pcd.err;
  ASSERT_EQ(rgbd.exit_code, 0) << rgbd.err;
  EXPECT_TRUE(pcd.err.empty()) << pcd.err;  // --quiet
  const auto a = Lines(pcd.out), b = Lines(rgbd.out);
  ASSERT_EQ(a.size(), 3u);
  ASSERT_EQ(b.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(a[i]["annotations"]["example.PointCount"][0]["features"]["finite"],
              b[i]["annotations"]["example.PointCount"][0]["features"]["finite"]);
  }
}

TEST_F(Cli, SetOverridesAParameterAndLimitStops) {
  const auto r = test::RunTool("percas", {"run", Pipeline("default.yaml"), "-i", *scene_ + "/pcd", "--limit",
                                          "2", "--set", "counter.min_valid_fraction=1.0"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto lines = Lines(r.out);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0]["dropped"]["by"], "counter");
  EXPECT_NE(r.err.find("2 frames processed, 2 dropped"), std::string::npos) << r.err;
}

TEST_F(Cli, InvalidOverrideAndDescriptorExitWithTwoAndSayWhy) {
  auto r = test::RunTool("percas", {"run", Pipeline("default.yaml"), "-i", *scene_ + "/pcd", "--set",
                                    "counter.min_depth=far"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "percas: --set counter.min_depth=far: expected a number, got 'far'\n");
  EXPECT_TRUE(r.out.empty());  // nothing ran

  const auto bad = test::TempDir("cli_bad") + "/bad.yaml";
  test::WriteTextFile(bad, "source: {type: pcd}\nsteps:\n  - annotator: PointCounter\n    params: {min_dept: 1}\n");
  r = test::RunTool("percas", {"validate", bad});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, bad + ":4:14: steps[0].params.min_dept: annotator PointCounter has no parameter "
                         "'min_dept' (it has: min_depth, max_depth, min_valid_fraction)\n");
}

TEST_F(Cli, BrokenFrameIsReportedAndTheRunContinues) {
  const auto dir = test::TempDir("cli_broken");
  fs::copy(*scene_ + "/pcd/scene_00000.pcd", dir + "/frame_0.pcd");
  fs::copy(*scene_ + "/pcd/scene_00001.pcd", dir + "/frame_1.pcd");
  fs::resize_file(dir + "/frame_0.pcd", 300);
  const auto r = test::RunTool("percas", {"run", Pipeline("default.yaml"), "-i", dir});
  EXPECT_EQ(r.exit_code, 1);  // a frame was lost: not a clean run
  EXPECT_NE(r.err.find("percas: frame 0 skipped: " + dir + "/frame_0.pcd: "), std::string::npos) << r.err;
  const auto lines = Lines(r.out);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0]["frame"], 1);
}

TEST_F(Cli, MissingInputIsAClearError) {
  const auto r = test::RunTool("percas", {"run", Pipeline("default.yaml"), "-i", "/no/such/frames"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.err, "percas: /no/such/frames: no such file or directory\n");
}

TEST_F(Cli, ValidateDescribeAndVersion) {
  auto r = test::RunTool("percas", {"validate", Pipeline("default.yaml"), Pipeline("default_rgbd.yaml")});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("default.yaml: ok (1 steps, pcd source)"), std::string::npos) << r.out;

  r = test::RunTool("percas", {"describe", "PointCounter"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("reads:  cloud\nwrites: example.PointCount\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("  min_valid_fraction: double = 0 in [0, 1]\n"), std::string::npos) << r.out;

  r = test::RunTool("percas", {"describe", "--annotators"});
  EXPECT_NE(r.out.find("\nPointCounter  Counts the points"), std::string::npos) << r.out;

  r = test::RunTool("percas", {"describe", "PointCountr"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.err, "percas: unknown annotator 'PointCountr'; did you mean PointCounter?\n");

  const std::string version = std::string("percas ") + PERCAS_VERSION_STRING + " (ABI " +
                              std::to_string(PERCAS_ABI_VERSION) + ")\n";
  for (const char* command : {"run", "validate", "describe", "synth"}) {
    r = test::RunTool("percas", {command, "--version"});
    EXPECT_EQ(r.exit_code, 0) << command;
    EXPECT_EQ(r.out, version) << command;
  }
  r = test::RunTool("percas", {"--version"});
  EXPECT_EQ(r.out, version);
  r = test::RunTool("percas", {"frobnicate"});
  EXPECT_EQ(r.exit_code, 2);
  r = test::RunTool("percas", {"run", "--help"});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("--set"), std::string::npos);
}

// A shipped descriptor is found by its name; the tabletop pipeline takes its
// source type from the input.
TEST_F(Cli, ShippedPipelinesRunByName) {
  auto r = test::RunTool("percas", {"validate", "tabletop"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("tabletop: ok ("), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("steps, auto source)"), std::string::npos) << r.out;
  r = test::RunTool("percas", {"run", "tabletop", "-i", *scene_ + "/rgbd", "-q", "-n", "1"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  ASSERT_EQ(Lines(r.out).size(), 1u);
  EXPECT_GT(Lines(r.out)[0]["objects"].size(), 0u);
  r = test::RunTool("percas", {"run", "no_such_pipeline", "-i", *scene_ + "/pcd"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no_such_pipeline: cannot open the pipeline descriptor (nor is it a shipped pipeline in "),
            std::string::npos)
      << r.err;
}

// One broken file on the plugin path is a warning for every command, and an
// error only where its annotators are needed.
TEST_F(Cli, ABrokenPluginIsAWarningUnlessItIsNeeded) {
  const std::string dir = test::TempDir("cli_broken_plugin");
  test::WriteTextFile(dir + "/percas_broken.so", "not an ELF file");
  auto r = test::RunTool("percas", {"--plugin-path", dir, "describe", "PointCounter"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("percas: warning: plugin " + dir + "/percas_broken.so cannot be loaded"), std::string::npos)
      << r.err;
  r = test::RunTool("percas", {"describe", "Zzzzzzzzzzzzzzzz", "--plugin-path", dir});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("plugins were searched in: " + dir + " "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("(add a directory with PERCAS_PLUGIN_PATH or --plugin-path)"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("; not loaded: plugin " + dir + "/percas_broken.so"), std::string::npos) << r.err;
}

// The source type follows the input: a PCD file given to a pipeline pinned
// to rgbd, and an rgbd directory given to one pinned to pcd, say what to do.
TEST_F(Cli, AMismatchedInputSaysWhichSourceFits) {
  const std::string pcd = *scene_ + "/pcd/scene_00000.pcd";
  auto r = test::RunTool("percas", {"run", Pipeline("tabletop_rgbd.yaml"), "-i", pcd, "-q"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find(pcd + ": a file, but an rgbd source reads a directory (rgb/, depth/, camera.yaml); for .pcd "
                             "files use a pcd pipeline, or leave source.type out so that the input decides"),
            std::string::npos)
      << r.err;
  r = test::RunTool("percas", {"run", Pipeline("default.yaml"), "-i", *scene_ + "/rgbd", "-q"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("holds no .pcd files; it is laid out as an rgbd directory (rgb/ and depth/)"), std::string::npos)
      << r.err;
  const std::string no_camera = test::TempDir("cli_no_camera");
  std::filesystem::create_directories(no_camera + "/rgb");
  std::filesystem::create_directories(no_camera + "/depth");
  r = test::RunTool("percas", {"run", Pipeline("default_rgbd.yaml"), "-i", no_camera, "-q"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("camera.yaml: cannot open the camera file; an rgbd directory needs camera.yaml with width, "
                       "height, fx, fy, cx, cy"),
            std::string::npos)
      << r.err;
}

}  // namespace
}  // namespace percas

namespace percas {
namespace {

std::vector<nlohmann::json> JsonLines(const std::string& text) {
  std::vector<nlohmann::json> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (!line.empty()) out.push_back(nlohmann::json::parse(line));
  }
  return out;
}

// robosherlock-kitchen: a counter with a wall behind it and a cupboard
// side to its left. Those two are not objects (they were 39k- and
// 35k-point "big boxes"); the milk carton and cereal box standing against
// the wall are, each whole. stderr holds PCL's console output, if any.
TEST(CliReal, KitchenWallsAreNotObjectsAndWhatStandsAgainstThemIs) {
  PERCAS_REQUIRE_SHARED(dir, "real/robosherlock-kitchen");
  const auto r = test::RunTool("percas", {"run", test::SourceDir() + "/pipelines/tabletop_rgbd.yaml", "-i", dir, "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.find("[pcl::"), std::string::npos) << r.err;
  const auto lines = JsonLines(r.out);
  ASSERT_EQ(lines.size(), 1u);
  int upright_boxes = 0;
  for (const auto& o : lines[0]["objects"]) {
    EXPECT_LT(o["points"].get<int>(), 20000) << o.dump();
    const auto roi = o["roi"];  // the milk and the cereal stand in the upper middle of the image
    if (o["shape"] == "box" && o["points"].get<int>() > 3000 && roi[1].get<int>() < 120 && roi[3].get<int>() > 80) {
      ++upright_boxes;
    }
  }
  EXPECT_EQ(upright_boxes, 2) << lines[0]["objects"].dump();
}

// slambook-dining: poses from visual odometry whose world is the first
// camera's optical frame (y down). The table is found from the data on the
// frames that show it, with a warning saying why the pose was not used.
TEST(CliReal, SlambookDiningTableIsFoundThoughItsWorldIsYDown) {
  PERCAS_REQUIRE_SHARED(dir, "real/slambook-dining");
  const auto r = test::RunTool("percas", {"run", test::SourceDir() + "/pipelines/tabletop_rgbd.yaml", "-i", dir, "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto lines = JsonLines(r.out);
  ASSERT_EQ(lines.size(), 5u);
  int with_support = 0, warned = 0;
  for (const auto& frame : lines) {
    bool support = false;
    for (const auto& p : frame["planes"]) support |= p["features"]["role"] == "support";
    with_support += support;
    if (frame.contains("warnings")) {
      for (const auto& w : frame["warnings"]) warned += w["message"].get<std::string>().find("world z is not up") != std::string::npos;
    }
    if (support) {
      EXPECT_GT(frame["objects"].size(), 0u);
    }
  }
  EXPECT_GE(with_support, 3);
  EXPECT_EQ(warned, with_support);
}

}  // namespace
}  // namespace percas
