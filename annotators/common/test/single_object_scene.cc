#include "single_object_scene.h"

#include <gtest/gtest.h>

#include "percas/testing/annotator_runner.h"
#include "percas/synth/scene_generator.h"
#include "support/test_support.h"

namespace percas::annotators::test {

Cas SegmentedSingleObject(ShapeName shape, const Eigen::Vector3d& dimensions, std::uint64_t seed,
                          const std::string& cluster_params) {
  synth::SceneSpec spec = synth::RandomScene(seed, {320, 240, 1, 1, false});
  spec.objects.resize(1);
  spec.objects[0].shape = shape;
  spec.objects[0].dimensions = dimensions;
  spec.objects[0].position = spec.table.center;
  synth::RenderedFrame frame = synth::Render(spec);
  Cas cas = percas::test::MakeCas(std::move(frame.cloud));
  cas.camera_to_world() = frame.spec.camera_to_world;
  testing::AnnotatorRunner normals("NormalEstimator");
  testing::AnnotatorRunner planes("PlaneAnnotator", "{min_inliers: 500}");
  testing::AnnotatorRunner clusters("ClusterExtractor", cluster_params);
  for (auto* step : {&normals, &planes, &clusters}) EXPECT_TRUE(step->Process(cas).ok());
  EXPECT_EQ(cas.hypotheses().size(), 1u);
  return cas;
}

}  // namespace percas::annotators::test
