#include <gtest/gtest.h>

#include <fstream>

#include "semantic_location_annotator/semantic_map.h"
#include "percas/error.h"
#include "percas/testing/annotator_runner.h"
#include "percas/typesystem/semantic_location.h"
#include "percas/synth/scene_generator.h"
#include "support/test_support.h"

namespace percas::annotators {
namespace {

std::string ErrorOf(const std::string& yaml) {
  try {
    ParseSemanticMap(yaml, "map.yaml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

TEST(SemanticMap, SmallestContainingYawedRegionWins) {
  const SemanticMap map = ParseSemanticMap(R"(
regions:
  - name: kitchen
    center: [0, 0, 1]
    size: [10, 10, 2]
  - name: counter
    center: [2, 0, 1.1]
    size: [2, 0.6, 0.4]
    yaw: 1.5707963267948966
)", "map.yaml");
  ASSERT_EQ(map.regions.size(), 2u);
  // The counter is turned by 90°: 0.9 m along world y is inside, 0.9 m along x is not.
  ASSERT_NE(map.Locate({2, 0.9, 1.0}), nullptr);
  EXPECT_EQ(map.Locate({2, 0.9, 1.0})->name, "counter");
  EXPECT_EQ(map.Locate({2.9, 0, 1.0})->name, "kitchen");
  EXPECT_EQ(map.Locate({2.32, 0, 1.0})->name, "kitchen");
  EXPECT_EQ(map.Locate({2.32, 0, 1.0}, 0.05)->name, "counter");  // within the margin
  EXPECT_EQ(map.Locate({20, 0, 1}), nullptr);
}

TEST(SemanticMap, ErrorsNameTheFileLineAndKey) {
  EXPECT_EQ(ErrorOf("regions:\n  - name: table\n    centre: [0, 0, 0]\n    size: [1, 1, 1]\n"),
            "map.yaml:3:5: regions[0].centre: unknown key (expected one of: center, name, size, yaw)");
  EXPECT_EQ(ErrorOf("regions:\n  - name: table\n    center: [0, 0]\n    size: [1, 1, 1]\n"),
            "map.yaml:3:13: regions[0].center: expected a list of three numbers [x, y, z]");
  EXPECT_EQ(ErrorOf("regions:\n  - name: table\n    center: [0, 0, 0]\n    size: [1, -1, 1]\n"),
            "map.yaml:4:11: regions[0].size: every side must be positive");
  EXPECT_EQ(ErrorOf("regions:\n  - name: t\n    center: [0, 0, 0]\n    size: [1, 1, 1]\n"
                    "  - name: t\n    center: [1, 0, 0]\n    size: [1, 1, 1]\n"),
            "map.yaml:5:11: regions[1].name: 't' is used twice");
  EXPECT_EQ(ErrorOf("regions:\n  - name: table\n    size: [1, 1, 1]\n"), "map.yaml:2:5: regions[0].center: missing");
  // Found by fuzz/semantic_map_fuzz.cc: a list as a key was yaml-cpp's bare "bad conversion".
  EXPECT_EQ(ErrorOf("regions:\n  - {name: t, center: [0, 0, 0], [1, 1, 1]}\n"),
            "map.yaml:2:34: regions[0].a key must be a name");
  EXPECT_EQ(ErrorOf("rooms: []\n"), "map.yaml:1:1: rooms: unknown key (expected one of: regions)");
  EXPECT_THROW(LoadSemanticMap("/nonexistent/map.yaml"), IoError);
  EXPECT_EQ(ErrorOf("regions:\n  - name: table\n    center: [0, 0, 0]\n    size: [1, 1, 1]\n    yaw: .nan\n"),
            "map.yaml:5:10: regions[0].yaw: '.nan' is not finite");
  EXPECT_EQ(ErrorOf("regions:\n  - name:\n    center: [0, 0, 0]\n    size: [1, 1, 1]\n"),
            "map.yaml:2:5: regions[0].name: empty");
  EXPECT_EQ(ErrorOf("regions:\n  - name: a\n    name: b\n    center: [0, 0, 0]\n    size: [1, 1, 1]\n"),
            "map.yaml:3:5: regions[0].name: given twice");
}

TEST(SemanticLocationAnnotator, ObjectsOfAGeneratedSceneAreOnTheTable) {
  const std::string dir = percas::test::TempDir("semantic_location");
  synth::RenderedFrame frame = synth::Render(synth::RandomScene(71, {320, 240, 3, 5, false}));
  const std::string map_path = dir + "/map.yaml";
  std::ofstream(map_path) << synth::SemanticMapYaml(frame);
  const auto camera_to_world = frame.spec.camera_to_world;
  Cas cas = percas::test::MakeCas(std::move(frame.cloud));
  cas.camera_to_world() = camera_to_world;
  testing::AnnotatorRunner normals("NormalEstimator");
  testing::AnnotatorRunner planes("PlaneAnnotator", "{min_inliers: 500}");
  testing::AnnotatorRunner clusters("ClusterExtractor");
  testing::AnnotatorRunner location("SemanticLocationAnnotator", "{map: '" + map_path + "'}");
  for (auto* step : {&normals, &planes, &clusters, &location}) ASSERT_TRUE(step->Process(cas).ok());
  ASSERT_GE(cas.hypotheses().size(), 3u);
  for (const auto& h : cas.hypotheses()) {
    const auto shown = synth::MajorityLabelOf(frame.labels, h.indices());
    if (shown.label < synth::kFirstObjectLabel) continue;
    const auto* at = h.Find<SemanticLocation>();
    ASSERT_NE(at, nullptr) << h.id();
    EXPECT_EQ(at->location, "table");
    const auto& truth = frame.objects[shown.label - synth::kFirstObjectLabel];
    // The visible centroid, seen from one side, lies within the object's footprint.
    EXPECT_NEAR(at->position_world.x(), truth.center_world.x(), 0.1);
    EXPECT_NEAR(at->position_world.y(), truth.center_world.y(), 0.1);
    EXPECT_GT(at->position_world.z(), frame.spec.table.height);
  }
}

TEST(SemanticLocationAnnotator, NoPoseNoLocationAndAMissingMapIsAnError) {
  const std::string dir = percas::test::TempDir("semantic_location_nopose");
  synth::RenderedFrame frame = synth::Render(synth::RandomScene(72, {320, 240, 2, 3, false}));
  std::ofstream(dir + "/map.yaml") << synth::SemanticMapYaml(frame);
  Cas cas = percas::test::MakeCas(std::move(frame.cloud));
  cas.AddHypothesis({0, 1, 2}, {});
  testing::AnnotatorRunner location("SemanticLocationAnnotator", "{map: '" + dir + "/map.yaml'}");
  ASSERT_TRUE(location.Process(cas).ok());
  EXPECT_EQ(cas.hypotheses().front().Find<SemanticLocation>(), nullptr);

  testing::AnnotatorRunner missing("SemanticLocationAnnotator", "{map: '" + dir + "/absent.yaml'}");
  const Status status = missing.Process(cas);
  EXPECT_FALSE(status.ok());
  EXPECT_NE(status.message().find("absent.yaml: cannot open the semantic map"), std::string::npos) << status.message();
}

}  // namespace
}  // namespace percas::annotators
