#include <gtest/gtest.h>

#include "percas/testing/annotator_runner.h"
#include "percas/synth/scene_generator.h"
#include "shape_annotator/shape_decision.h"
#include "support/test_support.h"

namespace percas::annotators {
namespace {

TEST(ShapeDecision, EvidenceOrder) {
  Footprint flat;
  flat.shape = FootprintShape::kFlat;
  EXPECT_EQ(DecideShape(&flat, {}, 0.6f).shape, ShapeName::kFlat);
  Footprint round;
  round.shape = FootprintShape::kRound;
  round.circle_ratio = 0.7f;
  PrimitiveFit sphere;
  sphere.model = PrimitiveModel::kSphere;
  sphere.inlier_ratio = 0.9f;
  PrimitiveFit cylinder;
  cylinder.model = PrimitiveModel::kCylinder;
  cylinder.inlier_ratio = 0.65f;
  EXPECT_EQ(DecideShape(&round, {&sphere, &cylinder}, 0.6f).shape, ShapeName::kSphere);
  const auto decided = DecideShape(&round, {&cylinder}, 0.6f);
  EXPECT_EQ(decided.shape, ShapeName::kCylinder);
  EXPECT_FLOAT_EQ(decided.confidence, 0.65f);
  EXPECT_EQ(DecideShape(&round, {}, 0.6f).shape, ShapeName::kCylinder);  // round, no 3-D fit
  EXPECT_FLOAT_EQ(DecideShape(&round, {}, 0.6f).confidence, 0.7f);
  Footprint box;
  box.shape = FootprintShape::kBox;
  box.line_ratio = 0.8f;
  EXPECT_EQ(DecideShape(&box, {}, 0.6f).shape, ShapeName::kBox);
  EXPECT_EQ(DecideShape(nullptr, {}, 0.6f).shape, ShapeName::kOther);
}

TEST(ShapeAnnotator, ShapesOfSyntheticScenes) {
  testing::AnnotatorRunner normals("NormalEstimator");
  testing::AnnotatorRunner planes("PlaneAnnotator", "{min_inliers: 500}");
  testing::AnnotatorRunner clusters("ClusterExtractor");
  testing::AnnotatorRunner footprint("PrimitiveShapeAnnotator");
  testing::AnnotatorRunner sac("SacModelAnnotator");
  testing::AnnotatorRunner shape("ShapeAnnotator");
  int right = 0, total = 0;
  std::map<std::string, int> confusion;
  for (std::uint64_t seed = 500; seed < 508; ++seed) {
    synth::RenderedFrame frame = synth::Render(synth::RandomScene(seed, {320, 240, 2, 6, false}));
    Cas cas = test::MakeCas(frame.cloud);
    cas.camera_to_world() = frame.spec.camera_to_world;
    for (auto* step : {&normals, &planes, &clusters, &footprint, &sac, &shape}) ASSERT_TRUE(step->Process(cas).ok());
    for (const auto& h : cas.hypotheses()) {
      const auto shown = synth::MajorityLabelOf(frame.labels, h.indices());
      if (shown.label < synth::kFirstObjectLabel) continue;
      const auto& truth = frame.objects[shown.label - synth::kFirstObjectLabel];
      if (truth.visible_points < 300) continue;
      ++total;
      const ShapeName found = h.Find<ShapeLabel>()->shape;
      right += found == truth.spec.shape;
      ++confusion[std::string(EnumName(truth.spec.shape)) + "->" + std::string(EnumName(found))];
    }
  }
  std::string summary;
  for (const auto& [k, n] : confusion) summary += k + ":" + std::to_string(n) + " ";
  ASSERT_GT(total, 10);
  EXPECT_GE(static_cast<double>(right) / total, 0.85) << right << " of " << total << ": " << summary;
}

}  // namespace
}  // namespace percas::annotators
