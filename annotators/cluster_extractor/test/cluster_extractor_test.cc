#include <gtest/gtest.h>

#include <pcl/console/print.h>

#include <map>

#include "normal_estimator/normal_estimation.h"
#include "plane_annotator/plane_detection.h"
#include "cluster_extractor/cluster_extraction.h"
#include "percas/error.h"
#include "percas/testing/annotator_runner.h"
#include "percas/typesystem/plane.h"
#include "percas/synth/scene_generator.h"
#include "support/test_support.h"

namespace percas::annotators {
namespace {

struct Scored {
  int truth_objects = 0;  // with enough visible points
  int matched = 0;        // truth objects with a cluster at IoU >= 0.5
  int clusters = 0;
  int true_clusters = 0;  // clusters matching some truth object at IoU >= 0.5
};

// Scores clusters against the renderer's label image.
Scored Score(const synth::RenderedFrame& frame, const std::vector<std::vector<int>>& clusters, int min_visible) {
  Scored s;
  s.clusters = static_cast<int>(clusters.size());
  const auto* labels = reinterpret_cast<const std::uint16_t*>(frame.labels.data());
  std::vector<char> cluster_matched(clusters.size(), 0);
  for (const auto& truth : frame.objects) {
    std::int64_t truth_points = 0;
    for (std::size_t i = 0; i < frame.cloud.size(); ++i) {
      truth_points += labels[i] == truth.label && PointCloud::IsValid(frame.cloud.positions()[i]);
    }
    if (truth.visible_points < min_visible) continue;
    ++s.truth_objects;
    for (std::size_t c = 0; c < clusters.size(); ++c) {
      std::int64_t shared = 0;
      for (int i : clusters[c]) shared += labels[i] == truth.label;
      const double iou = static_cast<double>(shared) /
                         static_cast<double>(truth_points + static_cast<std::int64_t>(clusters[c].size()) - shared);
      if (iou >= 0.5) {
        ++s.matched;
        cluster_matched[c] = 1;
        break;
      }
    }
  }
  for (char m : cluster_matched) s.true_clusters += m;
  return s;
}

std::vector<std::vector<int>> Segment(synth::RenderedFrame& frame) {
  EstimateNormals(frame.cloud, {});
  PlaneDetectionOptions plane_options;
  plane_options.min_inliers = 500;
  const auto planes = DetectPlanes(frame.cloud, frame.spec.camera_to_world, plane_options);
  for (const auto& p : planes) {
    if (p.role == PlaneRole::kSupport) return ExtractClusters(frame.cloud, p.coefficients, p.hull, {});
  }
  return {};
}

TEST(ClusterExtraction, RecoversSyntheticObjects) {
  Scored total;
  synth::GeneratorOptions options;
  options.width = 320;
  options.height = 240;
  options.include_flat = false;  // flat objects are the FlatObjectAnnotator's
  for (std::uint64_t seed = 200; seed < 210; ++seed) {
    synth::RenderedFrame frame = synth::Render(synth::RandomScene(seed, options));
    const Scored s = Score(frame, Segment(frame), 100);
    total.truth_objects += s.truth_objects;
    total.matched += s.matched;
    total.clusters += s.clusters;
    total.true_clusters += s.true_clusters;
  }
  ASSERT_GT(total.truth_objects, 20);
  const double recall = static_cast<double>(total.matched) / total.truth_objects;
  const double precision = static_cast<double>(total.true_clusters) / std::max(1, total.clusters);
  EXPECT_GE(recall, 0.9) << total.matched << " of " << total.truth_objects;
  EXPECT_GE(precision, 0.9) << total.true_clusters << " of " << total.clusters;
}

TEST(ClusterExtraction, TwoSeparateObjectsGiveTwoClustersWithTheirRois) {
  synth::SceneSpec spec = synth::RandomScene(5, {320, 240, 2, 2, false});
  spec.objects.resize(2);
  spec.objects[0].shape = ShapeName::kCylinder;
  spec.objects[0].dimensions = Eigen::Vector3d(0.08, 0.08, 0.12);
  spec.objects[1].shape = ShapeName::kBox;
  spec.objects[1].dimensions = Eigen::Vector3d(0.1, 0.15, 0.2);
  spec.objects[0].position = spec.table.center + Eigen::Vector2d(-0.12, 0.05);
  spec.objects[1].position = spec.table.center + Eigen::Vector2d(0.15, -0.05);
  synth::RenderedFrame frame = synth::Render(spec);
  const auto clusters = Segment(frame);
  ASSERT_EQ(clusters.size(), 2u);
  const Scored s = Score(frame, clusters, 50);
  EXPECT_EQ(s.matched, 2);
  const Roi roi = RoiOf(clusters[0], 320);
  EXPECT_GT(roi.width, 5);
  for (int i : clusters[0]) {
    EXPECT_GE(i % 320, roi.x);
    EXPECT_LT(i % 320, roi.x + roi.width);
  }
}

// A table (y = 0.3 m below the camera, z 0.6-1.5 m), a wall at its far
// edge and a box face standing on it: the wall bounds the table (no table
// beyond it), the box face does not (the table continues beside the box).
TEST(ClusterExtraction, AWallBoundingTheTableIsNotAnObjectABoxFaceIs) {
  std::vector<Eigen::Vector3f> points;
  std::vector<int> wall, face;
  for (float x = -0.5f; x <= 0.5f; x += 0.01f) {
    for (float z = 0.6f; z <= 1.5f; z += 0.01f) points.emplace_back(x, 0.3f, z);
    for (float y = -0.3f; y < 0.28f; y += 0.01f) {
      wall.push_back(static_cast<int>(points.size()));
      points.emplace_back(x, y, 1.5f);
    }
  }
  for (float x = -0.2f; x <= 0.2f; x += 0.005f) {
    for (float y = 0.f; y < 0.28f; y += 0.005f) {
      face.push_back(static_cast<int>(points.size()));
      points.emplace_back(x, y, 1.0f);
    }
  }
  PointCloud cloud(static_cast<int>(points.size()), 1);
  cloud.positions() = points;
  const Eigen::Vector4f support(0, -1, 0, 0.3f);
  EXPECT_TRUE(IsBoundingWall(cloud, wall, support));
  EXPECT_FALSE(IsBoundingWall(cloud, face, support));
}

// PCL's complaints ("RANSAC found no model") must not reach stderr between
// a run's progress lines: loading a plugin that uses PCL silences it.
TEST(ClusterExtractor, LoadingThePluginSilencesPclsConsole) {
  pcl::console::setVerbosityLevel(pcl::console::L_INFO);
  testing::AnnotatorRunner runner("ClusterExtractor");
  EXPECT_EQ(pcl::console::getVerbosityLevel(), pcl::console::L_ALWAYS);
}

TEST(ClusterExtractor, NoSupportPlaneMeansNoHypotheses) {
  testing::AnnotatorRunner runner("ClusterExtractor");
  Cas cas = test::MakeCas(test::MakePlaneCloud(20, 10, 1.f));
  ASSERT_TRUE(runner.Process(cas).ok());
  EXPECT_TRUE(cas.hypotheses().empty());
}

TEST(ClusterExtractor, PipelineOfThreeStepsThroughTheHarness) {
  synth::RenderedFrame frame = synth::Render(synth::RandomScene(11, {320, 240, 3, 3, false}));
  Cas cas = test::MakeCas(std::move(frame.cloud));
  cas.camera_to_world() = frame.spec.camera_to_world;
  testing::AnnotatorRunner normals("NormalEstimator");
  testing::AnnotatorRunner planes("PlaneAnnotator", "{min_inliers: 500}");
  testing::AnnotatorRunner clusters("ClusterExtractor", "{min_points: 50}");
  ASSERT_TRUE(normals.Process(cas).ok());
  ASSERT_TRUE(planes.Process(cas).ok());
  ASSERT_TRUE(clusters.Process(cas).ok());
  int visible = 0;
  for (const auto& o : frame.objects) visible += o.visible_points >= 50;
  EXPECT_EQ(static_cast<int>(cas.hypotheses().size()), visible);
  for (const auto& h : cas.hypotheses()) EXPECT_FALSE(h.roi().empty());
}

TEST(ClusterExtractor, InconsistentParametersAreRefusedBeforeTheFirstFrame) {
  try {
    testing::AnnotatorRunner runner("ClusterExtractor", "{min_height: 0.5, max_height: 0.2}");
    FAIL() << "contradicting parameters were accepted";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "ClusterExtractor: invalid parameters: min_height must be below max_height");
  }
}

}  // namespace
}  // namespace percas::annotators
