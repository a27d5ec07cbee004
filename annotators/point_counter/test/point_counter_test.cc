#include <gtest/gtest.h>

#include <limits>

#include "point_counter/point_count.h"
#include "point_counter/point_counter.h"
#include "percas/error.h"
#include "percas/testing/annotator_runner.h"

namespace percas::annotators {
namespace {

PointCloud DepthRamp() {
  // 10 points at z = 0.5, 1.0, ..., 5.0, plus two NaN points.
  PointCloud cloud(12, 1);
  for (int i = 0; i < 10; ++i) cloud.positions()[i] = Eigen::Vector3f(0, 0, 0.5f * (i + 1));
  return cloud;
}

Cas CasWith(PointCloud cloud) {
  Cas cas;
  cas.cloud() = std::move(cloud);
  return cas;
}

TEST(CountPoints, CountsFiniteAndInRangePoints) {
  const auto r = CountPoints(DepthRamp(), 1.0, 2.5);
  EXPECT_EQ(r.total, 12);
  EXPECT_EQ(r.finite, 10);
  EXPECT_EQ(r.in_range, 4);  // 1.0, 1.5, 2.0, 2.5: both ends inclusive
}

TEST(PointCounterAnnotator, AnnotatesTheSceneThroughTheHarness) {
  testing::AnnotatorRunner runner("PointCounter", "{min_depth: 1.0, max_depth: 2.5}");
  Cas cas = CasWith(DepthRamp());
  ASSERT_TRUE(runner.Process(cas).ok());
  const auto counts = cas.Select<PointCount>();
  ASSERT_EQ(counts.size(), 1u);
  EXPECT_EQ(counts[0]->in_range, 4);
  EXPECT_DOUBLE_EQ(counts[0]->valid_fraction, 4.0 / 12.0);
  EXPECT_EQ(cas.scene_annotations()[0].annotator, "PointCounter");
}

TEST(PointCounterAnnotator, DropsFramesWithTooFewValidPoints) {
  testing::AnnotatorRunner runner("PointCounter", "{min_valid_fraction: 0.5}");
  Cas cas = CasWith(DepthRamp());
  cas.RequireCloud().positions()[0].x() = std::numeric_limits<float>::quiet_NaN();
  const auto status = runner.Process(cas);  // 9 of 12 valid: kept
  EXPECT_TRUE(status.ok()) << status.message();
  Cas sparse = CasWith(PointCloud(100, 1));
  const auto dropped = runner.Process(sparse);
  EXPECT_EQ(dropped.code(), Status::Code::kDropFrame);
  EXPECT_NE(dropped.message().find("only 0.000000 of the points are valid"), std::string::npos)
      << dropped.message();
}

TEST(PointCounterAnnotator, FrameWithoutCloudIsAnErrorNotACrash) {
  testing::AnnotatorRunner runner("PointCounter");
  Cas cas;
  cas.set_source("image-only.png");
  const auto status = runner.Process(cas);
  EXPECT_EQ(status.code(), Status::Code::kError);
  EXPECT_EQ(status.message(), "exception in Process: frame 0 (image-only.png) has no point cloud");
}

TEST(PointCounterAnnotator, InconsistentParametersAreRefusedBeforeTheFirstFrame) {
  try {
    testing::AnnotatorRunner runner("PointCounter", "{min_depth: 5, max_depth: 1}");
    FAIL() << "contradicting parameters were accepted";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "PointCounter: invalid parameters: min_depth (5.000000) is above max_depth (1.000000)");
  }
}

TEST(PointCounterAnnotator, HarnessChecksParametersLikeAPipeline) {
  try {
    testing::AnnotatorRunner runner("PointCounter", "{max_depth: -1}");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "params of PointCounter:1:13: max_depth: is -1, below the minimum 0");
  }
}

}  // namespace
}  // namespace percas::annotators
