// percas run --overlay / --masks-preview, percas render and percas report,
// end to end through build/bin/percas on a generated sequence.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <regex>
#include <sstream>

#include "support/test_support.h"

namespace percas {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

class Pictures : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(test::TempDir("pictures"));
    const auto made = test::RunTool("percas", {"synth", "--out", *dir_ + "/frames", "--frames", "3", "--seed", "4"});
    ASSERT_EQ(made.exit_code, 0) << made.err;
    const auto run = test::RunTool("percas", {"run", "tabletop", "-i", *dir_ + "/frames/rgbd", "-o", *dir_ + "/results.jsonl",
                                              "--overlay", *dir_ + "/overlay", "--masks", *dir_ + "/masks",
                                              "--masks-preview", "-q"});
    ASSERT_EQ(run.exit_code, 0) << run.err;
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string* dir_;
};
std::string* Pictures::dir_ = nullptr;

std::vector<json> Lines(const std::string& path) {
  std::vector<json> out;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    if (!line.empty()) out.push_back(json::parse(line));
  }
  return out;
}

int DifferentPixels(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  cv::Mat gray;
  cv::transform(diff, gray, cv::Matx13f(1, 1, 1));
  return cv::countNonZero(gray);
}

TEST_F(Pictures, RunWritesAnOverlayPerFrameThatDiffersFromThePictureOnlyAroundObjects) {
  for (int i = 0; i < 3; ++i) {
    const std::string stem = "scene_0000" + std::to_string(i);
    const cv::Mat overlay = cv::imread(*dir_ + "/overlay/" + stem + ".png", cv::IMREAD_COLOR);
    const cv::Mat frame = cv::imread(*dir_ + "/frames/rgbd/rgb/" + stem + ".png", cv::IMREAD_COLOR);
    ASSERT_FALSE(overlay.empty()) << stem;
    ASSERT_EQ(overlay.size(), frame.size());
    const int changed = DifferentPixels(overlay, frame);
    EXPECT_GT(changed, 2000) << stem;                           // objects tinted, boxes, labels, the table outlined
    EXPECT_LT(changed, overlay.rows * overlay.cols / 2) << stem;  // the rest is the picture
  }
}

TEST_F(Pictures, MaskPreviewColoursObjectsAndLeavesTheRestBlack) {
  const cv::Mat mask = cv::imread(*dir_ + "/masks/scene_00000.png", cv::IMREAD_UNCHANGED);
  const cv::Mat preview = cv::imread(*dir_ + "/masks/scene_00000.preview.png", cv::IMREAD_COLOR);
  ASSERT_EQ(mask.type(), CV_16UC1);
  ASSERT_EQ(preview.type(), CV_8UC3);
  ASSERT_EQ(mask.size(), preview.size());
  int objects = 0, black_background = 0, background = 0;
  for (int y = 0; y < mask.rows; ++y) {
    for (int x = 0; x < mask.cols; ++x) {
      const bool dark = preview.at<cv::Vec3b>(y, x) == cv::Vec3b(0, 0, 0);
      if (mask.at<std::uint16_t>(y, x) == 0) {
        ++background;
        black_background += dark;
      } else {
        objects += !dark;
      }
    }
  }
  EXPECT_EQ(black_background, background);
  EXPECT_EQ(objects, cv::countNonZero(mask));
  EXPECT_GT(objects, 1000);
}

TEST_F(Pictures, MasksPreviewWithoutMasksIsRefused) {
  const auto r = test::RunTool("percas", {"run", "tabletop", "-i", *dir_ + "/frames/rgbd", "--masks-preview", "-q"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--masks-preview: give --masks DIR too"), std::string::npos) << r.err;
}

// Drawn afterwards from the JSON lines and masks, the picture is the one
// the run drew; without masks only boxes and labels are drawn.
TEST_F(Pictures, RenderFromAFinishedRunDrawsWhatTheRunDrew) {
  const auto with = test::RunTool("percas", {"render", *dir_ + "/results.jsonl", "--input", *dir_ + "/frames/rgbd",
                                             "--out", *dir_ + "/render", "--masks", *dir_ + "/masks"});
  ASSERT_EQ(with.exit_code, 0) << with.err;
  EXPECT_NE(with.err.find("3 frames drawn"), std::string::npos) << with.err;
  const auto without = test::RunTool("percas", {"render", *dir_ + "/results.jsonl", "--input", *dir_ + "/frames/rgbd",
                                                "--out", *dir_ + "/boxes", "-q"});
  ASSERT_EQ(without.exit_code, 0) << without.err;
  for (int i = 0; i < 3; ++i) {
    const std::string stem = "scene_0000" + std::to_string(i);
    const cv::Mat run = cv::imread(*dir_ + "/overlay/" + stem + ".png", cv::IMREAD_COLOR);
    const cv::Mat rendered = cv::imread(*dir_ + "/render/" + stem + ".png", cv::IMREAD_COLOR);
    const cv::Mat boxes = cv::imread(*dir_ + "/boxes/" + stem + ".png", cv::IMREAD_COLOR);
    const cv::Mat frame = cv::imread(*dir_ + "/frames/rgbd/rgb/" + stem + ".png", cv::IMREAD_COLOR);
    ASSERT_FALSE(rendered.empty() || boxes.empty());
    EXPECT_EQ(DifferentPixels(run, rendered), 0) << stem;
    const int box_pixels = DifferentPixels(boxes, frame);
    EXPECT_GT(box_pixels, 500) << stem;
    EXPECT_LT(box_pixels, DifferentPixels(run, frame)) << stem;  // no tint
  }
}

TEST_F(Pictures, RenderNamesTheLineWhoseFrameIsNotAmongTheInputs) {
  const std::string results = *dir_ + "/foreign.jsonl";
  std::ofstream(results) << "{\"frame\":0,\"source\":\"/nowhere/x.pcd\",\"timing_ms\":{\"total\":1},\"objects\":[]}\n"
                         << "not json\n";
  const auto r = test::RunTool("percas", {"render", results, "--input", *dir_ + "/frames/rgbd", "--out", *dir_ + "/foreign"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find(results + ":1: frame /nowhere/x.pcd is not among the --input frames"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(results + ":2: not a line of percas run"), std::string::npos) << r.err;
}

// The report's figures are those of the JSON lines; it loads nothing from
// outside itself and is well-formed.
TEST_F(Pictures, ReportIsOneSelfContainedWellFormedPageWithTheRunsFigures) {
  // The run's lines plus a frame with a failure, a warning and markup in its message.
  std::string text = test::ReadTextFile(*dir_ + "/results.jsonl");
  text += "{\"frame\":3,\"source\":\"x/scene_9.pcd\",\"timing_ms\":{\"total\":99.5,\"normals\":50},\"objects\":[],"
          "\"failures\":[{\"step\":\"planes\",\"message\":\"no <plane> & no table\"}],"
          "\"warnings\":[{\"step\":\"clusters\",\"message\":\"0 clusters\"}]}\n";
  const std::string results = *dir_ + "/report_input.jsonl";
  test::WriteTextFile(results, text);
  const std::string page = *dir_ + "/report.html";
  const auto r = test::RunTool("percas", {"report", results, "-o", page, "--overlays", *dir_ + "/overlay"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string html = test::ReadTextFile(page);

  // The median and p95 (nearest rank) of the total over the four frames.
  std::vector<double> totals;
  for (const auto& line : Lines(results)) totals.push_back(line["timing_ms"]["total"].get<double>());
  std::sort(totals.begin(), totals.end());
  ASSERT_EQ(totals.size(), 4u);
  char expected[128];
  std::snprintf(expected, sizeof expected, "<tr><td>total</td><td class=\"n\">4</td><td class=\"n\">%.1f</td><td class=\"n\">%.1f</td>",
                totals[1], totals[3]);
  EXPECT_NE(html.find(expected), std::string::npos) << expected;
  EXPECT_NE(html.find("<tr><td>normals</td><td class=\"n\">4</td>"), std::string::npos);
  EXPECT_NE(html.find("no &lt;plane&gt; &amp; no table"), std::string::npos);
  EXPECT_NE(html.find("<tr class=\"warning\"><td class=\"n\">3</td>"), std::string::npos);
  // Three overlay thumbnails embedded (the fourth frame has none).
  std::size_t thumbnails = 0;
  for (auto at = html.find("<img src=\"data:image/jpeg;base64,"); at != std::string::npos; at = html.find("<img src=\"data:", at + 1)) {
    ++thumbnails;
  }
  EXPECT_EQ(thumbnails, 3u);
  // Nothing is fetched: every src is a data URI, no stylesheet or script links.
  const std::regex external(R"((src|href)\s*=\s*"(?!data:))");
  EXPECT_FALSE(std::regex_search(html, external));
  EXPECT_EQ(html.find("<link"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);

  const std::string xmllint = test::FindOnPath("xmllint");
  if (xmllint.empty()) GTEST_SKIP() << "xmllint is not installed (scripts/install-deps.sh installs it)";
  const auto lint = test::RunProgram(xmllint, {"--noout", page});
  EXPECT_EQ(lint.exit_code, 0) << lint.err;
}

// A real browser loads the report from disk and finds its tables.
TEST_F(Pictures, ReportLoadsInAHeadlessBrowser) {
  const std::string chromium = test::FindOnPath("chromium");
  if (chromium.empty()) GTEST_SKIP() << "chromium is not installed (scripts/install-deps.sh installs it)";
  const std::string page = *dir_ + "/browser_report.html";
  ASSERT_EQ(test::RunTool("percas", {"report", *dir_ + "/results.jsonl", "-o", page}).exit_code, 0);
  const auto dom = test::RunProgram(chromium, {"--headless", "--no-sandbox", "--disable-gpu", "--dump-dom", "file://" + page});
  ASSERT_EQ(dom.exit_code, 0) << dom.err;
  EXPECT_NE(dom.out.find("<table id=\"steps\">"), std::string::npos) << dom.out.substr(0, 500);
  EXPECT_NE(dom.out.find("<td>clusters</td>"), std::string::npos);
  EXPECT_NE(dom.out.find("3 frames"), std::string::npos);
  // The picture docs/pictures.md shows (scripts/update-doc-screenshots.sh copies it).
  const fs::path shots = fs::path(test::BinaryDir()) / "docs-screenshots";
  fs::create_directories(shots);
  const std::string overlaid = *dir_ + "/browser_report_thumbs.html";
  ASSERT_EQ(test::RunTool("percas", {"report", *dir_ + "/results.jsonl", "-o", overlaid, "--overlays", *dir_ + "/overlay"}).exit_code, 0);
  const auto shot = test::RunProgram(chromium, {"--headless", "--no-sandbox", "--disable-gpu", "--window-size=1100,1600",
                                                "--screenshot=" + (shots / "report.jpeg").string(), "file://" + overlaid});
  ASSERT_EQ(shot.exit_code, 0) << shot.err;
  EXPECT_EQ(cv::imread((shots / "report.jpeg").string()).cols, 1100);
}

}  // namespace
}  // namespace percas
