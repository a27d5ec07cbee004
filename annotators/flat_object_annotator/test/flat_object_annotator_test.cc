#include <gtest/gtest.h>

#include "percas/testing/annotator_runner.h"
#include "scene_generator.h"
#include "support/test_support.h"

namespace percas::annotators {
namespace {

TEST(FlatObjectAnnotator, FindsFlatObjectsTheClusterExtractorMisses) {
  testing::AnnotatorRunner normals("NormalEstimator");
  testing::AnnotatorRunner planes("PlaneAnnotator", "{min_inliers: 500}");
  testing::AnnotatorRunner clusters("ClusterExtractor");
  testing::AnnotatorRunner flats("FlatObjectAnnotator", "{min_points: 40}");
  int flat_truth = 0, flat_found = 0, false_found = 0;
  for (std::uint64_t seed = 600; seed < 620; ++seed) {
    synth::SceneSpec spec = synth::RandomScene(seed, {320, 240, 2, 5, true});
    if (std::none_of(spec.objects.begin(), spec.objects.end(),
                     [](const synth::ObjectSpec& o) { return o.shape == ShapeName::kFlat; })) {
      continue;
    }
    synth::RenderedFrame frame = synth::Render(spec);
    Cas cas = test::MakeCas(frame.cloud);
    cas.camera_to_world() = frame.spec.camera_to_world;
    for (auto* step : {&normals, &planes, &clusters}) ASSERT_TRUE(step->Process(cas).ok());
    const std::size_t before = cas.hypotheses().size();
    ASSERT_TRUE(flats.Process(cas).ok());
    std::set<std::uint16_t> found;
    for (std::size_t k = before; k < cas.hypotheses().size(); ++k) {
      const auto shown = synth::MajorityLabelOf(frame.labels, cas.hypotheses()[k].indices());
      const bool is_flat = shown.label >= synth::kFirstObjectLabel &&
                           frame.objects[shown.label - synth::kFirstObjectLabel].spec.shape == ShapeName::kFlat;
      if (is_flat) {
        found.insert(shown.label);
      } else {
        ++false_found;
      }
    }
    for (const auto& o : frame.objects) {
      if (o.spec.shape != ShapeName::kFlat || o.visible_points < 100) continue;
      ++flat_truth;
      flat_found += found.count(o.label) > 0;
    }
  }
  ASSERT_GE(flat_truth, 4);
  EXPECT_GE(static_cast<double>(flat_found) / flat_truth, 0.8) << flat_found << " of " << flat_truth;
  EXPECT_LE(false_found, 1);
}

}  // namespace
}  // namespace percas::annotators
