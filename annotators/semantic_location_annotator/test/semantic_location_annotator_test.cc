#include <gtest/gtest.h>

#include <fstream>

#include "percas/error.h"
#include "percas/testing/annotator_runner.h"
#include "percas/typesystem/semantic_location.h"
#include "percas/synth/scene_generator.h"
#include "support/test_support.h"

namespace percas::annotators {
namespace {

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
