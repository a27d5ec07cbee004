#include <gtest/gtest.h>

#include "geometry_annotator/box_fitting.h"
#include "percas/testing/annotator_runner.h"
#include "percas/typesystem/color_labels.h"
#include "percas/typesystem/footprint.h"
#include "percas/typesystem/oriented_box.h"
#include "percas/synth/scene_generator.h"
#include "support/test_support.h"

namespace percas::annotators {
namespace {

TEST(BoxFitting, ExactBoxOfPointsOnAPlane) {
  // Corners and face points of a 0.3 × 0.1 × 0.2 box standing on z = 0
  // (normal +z towards a camera above), rotated 30° about z.
  PointCloud cloud(1000, 1);
  const Eigen::Matrix3f r = Eigen::AngleAxisf(0.5236f, Eigen::Vector3f::UnitZ()).toRotationMatrix();
  std::vector<int> indices;
  for (int i = 0; i < 1000; ++i) {
    const float a = static_cast<float>(i % 10) / 9.f - 0.5f, b = static_cast<float>((i / 10) % 10) / 9.f - 0.5f;
    const float c = static_cast<float>(i / 100) / 9.f;
    cloud.positions()[static_cast<std::size_t>(i)] = r * Eigen::Vector3f(0.3f * a, 0.1f * b, 0.2f * c) +
                                                     Eigen::Vector3f(1, 2, 0);
    indices.push_back(i);
  }
  const BoxFit fit = FitBoxOnPlane(cloud, indices, Eigen::Vector4f(0, 0, 1, 0));
  EXPECT_NEAR(fit.extent.x(), 0.3f, 1e-4f);
  EXPECT_NEAR(fit.extent.y(), 0.1f, 1e-4f);
  EXPECT_NEAR(fit.extent.z(), 0.2f, 0.01f);  // 99th percentile of the heights
  EXPECT_TRUE(fit.position.head<2>().isApprox(Eigen::Vector2f(1, 2), 1e-4f));
  const Eigen::Vector3f x_axis = fit.orientation * Eigen::Vector3f::UnitX();
  EXPECT_NEAR(std::abs(x_axis.dot(r.col(0))), 1.f, 1e-4f);
  const Eigen::Vector3f z_axis = fit.orientation * Eigen::Vector3f::UnitZ();
  EXPECT_NEAR(z_axis.z(), 1.f, 1e-5f);
  EXPECT_NEAR(fit.volume_litres, 6.0, 0.35);
  EXPECT_EQ(SizeOfVolume(fit.volume_litres), SizeName::kBig);
  EXPECT_EQ(SizeOfVolume(0.49), SizeName::kSmall);
  EXPECT_EQ(SizeOfVolume(3.0), SizeName::kMedium);
}

// The example: a red 8 cm (tall) cylinder is red, small, centroid within 1 cm.
TEST(BoxFitting, RoundCompletionGrowsToTheDiameterAndIgnoresBadCircles) {
  const Eigen::Vector4f table(0, 0, -1, 1);  // z = 1 m, normal towards the sensor
  BoxFit half;  // the front half of a 8 cm can, 10 cm tall
  half.extent = Eigen::Vector3f(0.08f, 0.04f, 0.10f);
  half.position = Eigen::Vector3f(0, 0, 0.95f);
  half.volume_litres = 0.32;
  const BoxFit whole = CompleteRoundFootprint(half, table, Eigen::Vector3f(0.01f, 0.02f, 1.0f), 0.04f);
  EXPECT_FLOAT_EQ(whole.extent.x(), 0.08f);
  EXPECT_FLOAT_EQ(whole.extent.y(), 0.08f);
  EXPECT_FLOAT_EQ(whole.extent.z(), 0.10f);
  EXPECT_NEAR(whole.volume_litres, 0.64, 1e-6);
  EXPECT_NEAR(whole.position.x(), 0.01f, 1e-6f);  // centred on the circle, half the height up
  EXPECT_NEAR(whole.position.y(), 0.02f, 1e-6f);
  EXPECT_NEAR(whole.position.z(), 0.95f, 1e-6f);
  const BoxFit ignored = CompleteRoundFootprint(half, table, Eigen::Vector3f(0, 0, 1), 0.3f);
  EXPECT_EQ(ignored.extent, half.extent);
}

TEST(GeometryAnnotator, RedEightCentimetreCylinder) {
  synth::SceneSpec spec = synth::RandomScene(21, {320, 240, 1, 1, false});
  spec.objects.resize(1);
  auto& can = spec.objects[0];
  can.shape = ShapeName::kCylinder;
  can.color = ColorName::kRed;
  can.dimensions = Eigen::Vector3d(0.065, 0.065, 0.08);  // box volume 0.34 L
  can.position = spec.table.center;
  synth::RenderedFrame frame = synth::Render(spec);
  Cas cas = test::MakeCas(std::move(frame.cloud));
  cas.camera_to_world() = frame.spec.camera_to_world;
  testing::AnnotatorRunner normals("NormalEstimator");
  testing::AnnotatorRunner planes("PlaneAnnotator", "{min_inliers: 500}");
  testing::AnnotatorRunner clusters("ClusterExtractor");
  testing::AnnotatorRunner colors("ColorAnnotator");
  testing::AnnotatorRunner geometry("GeometryAnnotator");
  for (auto* step : {&normals, &planes, &clusters, &colors, &geometry}) ASSERT_TRUE(step->Process(cas).ok());
  ASSERT_EQ(cas.hypotheses().size(), 1u);
  const Hypothesis& h = cas.hypotheses().front();
  EXPECT_EQ(h.Find<ColorLabels>()->colors.front(), ColorName::kRed);
  EXPECT_EQ(h.Find<SizeLabel>()->size, SizeName::kSmall);
  const OrientedBox* box = h.Find<OrientedBox>();
  ASSERT_NE(box, nullptr);
  const Eigen::Vector3f truth_centroid = frame.objects[0].visible_centroid_camera.cast<float>();
  EXPECT_LT((box->centroid - truth_centroid).norm(), 0.01f);
  EXPECT_NEAR(box->extent.z(), 0.08f, 0.01f);            // height above the table
  EXPECT_LT(box->extent.x(), 0.065f + 0.015f);           // the footprint is at most the can's
  EXPECT_NE(cas.Find(box->supporting_plane), nullptr);   // references the support plane
}

TEST(GeometryAnnotator, RoundFootprintCompletesThePartialViewOfACan) {
  // A 9 cm × 20 cm can (1.6 L, medium), seen from one side.
  synth::SceneSpec spec = synth::RandomScene(23, {320, 240, 1, 1, false});
  spec.objects.resize(1);
  spec.objects[0].shape = ShapeName::kCylinder;
  spec.objects[0].dimensions = Eigen::Vector3d(0.09, 0.09, 0.2);
  spec.objects[0].position = spec.table.center;
  synth::RenderedFrame frame = synth::Render(spec);
  Cas cas = test::MakeCas(std::move(frame.cloud));
  cas.camera_to_world() = frame.spec.camera_to_world;
  testing::AnnotatorRunner normals("NormalEstimator");
  testing::AnnotatorRunner planes("PlaneAnnotator", "{min_inliers: 500}");
  testing::AnnotatorRunner clusters("ClusterExtractor");
  testing::AnnotatorRunner footprint("PrimitiveShapeAnnotator");
  testing::AnnotatorRunner plain("GeometryAnnotator", "{complete_round: false}");
  testing::AnnotatorRunner completed("GeometryAnnotator");
  for (auto* step : {&normals, &planes, &clusters, &footprint, &plain, &completed}) ASSERT_TRUE(step->Process(cas).ok());
  ASSERT_EQ(cas.hypotheses().size(), 1u);
  const Hypothesis& h = cas.hypotheses().front();
  ASSERT_EQ(h.Find<Footprint>()->shape, FootprintShape::kRound);
  const auto boxes = h.Select<OrientedBox>();
  const auto sizes = h.Select<SizeLabel>();
  ASSERT_EQ(boxes.size(), 2u);
  EXPECT_GE(boxes[1]->extent.x(), boxes[0]->extent.x());  // completion never shrinks a box
  EXPECT_GE(boxes[1]->extent.y(), boxes[0]->extent.y());
  EXPECT_NEAR(boxes[1]->extent.x(), 0.09f, 0.012f);
  EXPECT_NEAR(boxes[1]->extent.y(), 0.09f, 0.012f);
  EXPECT_NEAR(boxes[1]->extent.z(), 0.2f, 0.012f);
  EXPECT_EQ(sizes[1]->size, SizeName::kMedium);
  // The completed box is centred on the can's axis.
  const Eigen::Vector3f axis = frame.objects[0].center_camera.cast<float>();
  EXPECT_LT((boxes[1]->position - axis).norm(), 0.015f);
}

TEST(GeometryAnnotator, SizeClassesOnSyntheticScenes) {
  testing::AnnotatorRunner normals("NormalEstimator");
  testing::AnnotatorRunner planes("PlaneAnnotator", "{min_inliers: 500}");
  testing::AnnotatorRunner clusters("ClusterExtractor");
  testing::AnnotatorRunner footprint("PrimitiveShapeAnnotator");
  testing::AnnotatorRunner geometry("GeometryAnnotator");
  int right = 0, total = 0, height_ok = 0;
  for (std::uint64_t seed = 400; seed < 408; ++seed) {
    synth::RenderedFrame frame = synth::Render(synth::RandomScene(seed, {320, 240, 2, 6, false}));
    Cas cas = test::MakeCas(std::move(frame.cloud));
    cas.camera_to_world() = frame.spec.camera_to_world;
    for (auto* step : {&normals, &planes, &clusters, &footprint, &geometry}) ASSERT_TRUE(step->Process(cas).ok());
    for (const auto& h : cas.hypotheses()) {
      const auto shown = synth::MajorityLabelOf(frame.labels, h.indices());
      if (shown.label < synth::kFirstObjectLabel) continue;
      const auto& truth = frame.objects[shown.label - synth::kFirstObjectLabel];
      if (truth.visible_points < 300) continue;  // heavily occluded or cut off by the image border
      ++total;
      right += h.Find<SizeLabel>()->size == truth.size;
      height_ok += std::abs(h.Find<OrientedBox>()->extent.z() - truth.spec.dimensions.z()) < 0.015;
    }
  }
  ASSERT_GT(total, 10);
  EXPECT_GE(static_cast<double>(height_ok) / total, 0.9) << height_ok << " of " << total;
  // Round footprints are completed; boxes seen from one face stay short.
  EXPECT_GE(static_cast<double>(right) / total, 0.8) << right << " of " << total;
}

}  // namespace
}  // namespace percas::annotators
