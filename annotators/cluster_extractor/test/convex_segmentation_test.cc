#include <gtest/gtest.h>

#include <map>
#include <numbers>
#include <set>

#include "normal_estimator/normal_estimation.h"
#include "plane_annotator/plane_detection.h"
#include "cluster_extractor/cluster_extraction.h"
#include "cluster_extractor/convex_segmentation.h"
#include "cluster_extractor/test/real_frame_segmentation.h"
#include "percas/io/pcd_io.h"
#include "percas/synth/scene_generator.h"
#include "support/test_support.h"

namespace percas::annotators {
namespace {

// Two faces of a roof ridge (convex) and of a valley (concave), 90 degrees
// apart, seen from above (normals towards the sensor at the origin).
TEST(ConvexlyConnected, RidgesJoinValleysAreCut) {
  const ConvexSegmentationOptions o;
  const float s = 0.70710678f;
  // Ridge along y at z = 1: faces slope away from the camera on both sides.
  EXPECT_TRUE(ConvexlyConnected({-0.02f, 0, 1.02f}, {-s, 0, -s}, {0.02f, 0, 1.02f}, {s, 0, -s}, o));
  // Valley: faces slope towards the camera on both sides.
  EXPECT_FALSE(ConvexlyConnected({-0.02f, 0, 0.98f}, {s, 0, -s}, {0.02f, 0, 0.98f}, {-s, 0, -s}, o));
  // A shallow valley (20 degrees between the normals) is within the default tolerance.
  const float a = 10.f * std::numbers::pi_v<float> / 180.f;
  const Eigen::Vector3f left(std::sin(a), 0, -std::cos(a)), right(-std::sin(a), 0, -std::cos(a));
  EXPECT_TRUE(ConvexlyConnected({-0.02f, 0, 1.f}, left, {0.02f, 0, 1.f}, right, o));
  ConvexSegmentationOptions strict;
  strict.concavity_tolerance_deg = 5.f;
  EXPECT_FALSE(ConvexlyConnected({-0.02f, 0, 1.f}, left, {0.02f, 0, 1.f}, right, strict));
  // Coplanar patches always join, in either order.
  EXPECT_TRUE(ConvexlyConnected({0, 0, 1}, {0, 0, -1}, {0.02f, 0, 1}, {0, 0, -1}, o));
  EXPECT_TRUE(ConvexlyConnected({0.02f, 0, 1}, {0, 0, -1}, {0, 0, 1}, {0, 0, -1}, o));
}

struct PairScore {
  int objects = 0;  // with at least 300 visible points
  int own = 0;      // the best-overlapping cluster has IoU >= 0.5
};

PairScore ScoreClutter(bool split, int scenes) {
  PairScore score;
  synth::ClutterSceneOptions options;
  for (int seed = 0; seed < scenes; ++seed) {
    synth::RenderedFrame frame = synth::Render(synth::RandomClutterScene(static_cast<std::uint64_t>(seed), options));
    EstimateNormals(frame.cloud, {});
    PlaneDetectionOptions plane_options;
    plane_options.min_inliers = 500;
    ClusterOptions cluster_options;
    cluster_options.split_concave = split;
    std::vector<std::vector<int>> clusters;
    for (const auto& p : DetectPlanes(frame.cloud, frame.spec.camera_to_world, plane_options)) {
      if (p.role == PlaneRole::kSupport) clusters = ExtractClusters(frame.cloud, p.coefficients, p.hull, cluster_options);
    }
    const auto* labels = reinterpret_cast<const std::uint16_t*>(frame.labels.data());
    for (const auto& truth : frame.objects) {
      std::int64_t truth_points = 0;
      for (std::size_t i = 0; i < frame.cloud.size(); ++i) {
        truth_points += labels[i] == truth.label && PointCloud::IsValid(frame.cloud.positions()[i]);
      }
      if (truth_points < 300) continue;
      ++score.objects;
      double best = 0;
      for (const auto& c : clusters) {
        std::int64_t shared = 0;
        for (int i : c) shared += labels[i] == truth.label;
        best = std::max(best, static_cast<double>(shared) /
                                  static_cast<double>(truth_points + static_cast<std::int64_t>(c.size()) - shared));
      }
      score.own += best >= 0.5;
    }
  }
  return score;
}

// Touching pairs whose faces meet at a concave edge, and stacked pairs,
// come apart by geometry alone; pairs whose visible faces are coplanar
// need colour (a later step), so the bar is below one.
TEST(ConvexSegmentation, SplitsTouchingAndStackedObjectsOfGeneratedScenes) {
  const PairScore with = ScoreClutter(true, 10);
  const PairScore without = ScoreClutter(false, 10);
  ASSERT_GT(with.objects, 30);
  EXPECT_GE(static_cast<double>(with.own) / with.objects, 0.7) << with.own << " of " << with.objects;
  EXPECT_LE(static_cast<double>(without.own) / without.objects, 0.6) << without.own << " of " << without.objects;
  std::printf("own hypothesis: %d of %d split, %d of %d unsplit\n", with.own, with.objects, without.own, without.objects);
}

// A box is one segment: its faces meet at convex edges.
TEST(ConvexSegmentation, KeepsOneBoxWhole) {
  synth::SceneSpec spec = synth::RandomScene(5, {320, 240, 1, 1, false});
  spec.objects.resize(1);
  spec.objects[0].shape = ShapeName::kBox;
  spec.objects[0].dimensions = Eigen::Vector3d(0.16, 0.12, 0.2);
  spec.objects[0].position = spec.table.center;
  spec.objects[0].yaw = 0.6;
  synth::RenderedFrame frame = synth::Render(spec);
  EstimateNormals(frame.cloud, {});
  PlaneDetectionOptions plane_options;
  plane_options.min_inliers = 500;
  for (const auto& p : DetectPlanes(frame.cloud, frame.spec.camera_to_world, plane_options)) {
    if (p.role != PlaneRole::kSupport) continue;
    EXPECT_EQ(ExtractClusters(frame.cloud, p.coefficients, p.hull, {}).size(), 1u);
    return;
  }
  FAIL() << "no support plane";
}

// Real Kinect frame of mOSD: a box lying on a larger box. Each must be its
// own segment (IoU >= 0.5 with its labelled part).
TEST(ConvexSegmentation, SplitsRealStackedBoxes) {
  PERCAS_REQUIRE_SHARED(path, "real/mosd-learn/learn17.pcd");
  PointCloud cloud = ReadPcd(path);
  ASSERT_TRUE(cloud.has_labels());
  const std::vector<std::uint32_t> truth = cloud.labels();
  EstimateNormals(cloud, {});
  std::vector<std::vector<int>> clusters;
  for (const auto& p : DetectPlanes(cloud, std::nullopt, {})) {
    if (p.role == PlaneRole::kSupport) clusters = ExtractClusters(cloud, p.coefficients, p.hull, {});
  }
  std::map<std::uint32_t, std::int64_t> part_points;
  for (std::uint32_t l : truth) {
    if (l >= 20) ++part_points[l];
  }
  int found = 0;
  for (const auto& [label, points] : part_points) {
    if (points < 300) continue;
    double best = 0;
    for (const auto& c : clusters) {
      std::int64_t shared = 0;
      for (int i : c) shared += truth[static_cast<std::size_t>(i)] == label;
      best = std::max(best, static_cast<double>(shared) / static_cast<double>(points + static_cast<std::int64_t>(c.size()) - shared));
    }
    found += best >= 0.5;
  }
  EXPECT_EQ(found, 2) << clusters.size() << " clusters";
}

// Every point of the component lands in exactly one segment.
TEST(ConvexSegmentation, PartitionsTheComponent) {
  synth::RenderedFrame frame = synth::Render(synth::RandomClutterScene(3, {320, 240, 2, 2, 0.001}));
  EstimateNormals(frame.cloud, {});
  std::vector<int> component;
  const auto* labels = reinterpret_cast<const std::uint16_t*>(frame.labels.data());
  for (std::size_t i = 0; i < frame.cloud.size(); ++i) {
    if (labels[i] >= frame.objects.front().label && PointCloud::IsValid(frame.cloud.positions()[i])) {
      component.push_back(static_cast<int>(i));
    }
  }
  ASSERT_GT(component.size(), 500u);
  const auto parts = SplitAtConcaveBoundaries(frame.cloud, component, {});
  std::multiset<int> seen;
  for (const auto& p : parts) seen.insert(p.begin(), p.end());
  EXPECT_EQ(seen.size(), component.size());
  EXPECT_EQ(std::set<int>(seen.begin(), seen.end()).size(), component.size());
  for (std::size_t k = 1; k < parts.size(); ++k) EXPECT_GE(parts[k - 1].size(), parts[k].size());
}

// Unorganized copies of real mOSD frames are split in their sensor view,
// on patches of the pixel grid as the organized frames are: two boxes
// stacked (learn20) come apart, where voxel patches straddling the crease
// had kept them one hypothesis (IoU 0.50 and 0.48); and a box in front of
// another (learn0) stays one part each, where the view at the sensor's own
// resolution but not aligned with it had empty lines cutting each into
// three.
TEST(SplitAtConcaveBoundaries, AnUnorganizedCloudIsSplitInItsSensorView) {
  PERCAS_REQUIRE_SHARED(stacked, "real/mosd-learn/learn20.pcd");
  PERCAS_REQUIRE_SHARED(in_front, "real/mosd-learn/learn0.pcd");
  const auto s = cluster_test::SegmentRealFrame(stacked, {}, true);
  EXPECT_GE(cluster_test::BestIou(s, 20), 0.8);
  EXPECT_GE(cluster_test::BestIou(s, 30), 0.8);
  const auto f = cluster_test::SegmentRealFrame(in_front, {}, true);
  EXPECT_GE(cluster_test::BestIou(f, 20), 0.8);
  EXPECT_GE(cluster_test::BestIou(f, 30), 0.8);
  EXPECT_EQ(f.clusters.size(), 2u);
}

}  // namespace
}  // namespace percas::annotators
