#include <gtest/gtest.h>

#include <percas/testing/annotator_runner.h>
#include <percas/types/feature_json.h>

#include "depth_stats.h"
#include "depth_statistics.h"

// The pure algorithm, without the framework.
TEST(Summarize, MedianOfMeasuredPoints) {
  percas::PointCloud cloud(5, 1);  // starts as 5 NaN points
  cloud.positions()[0] = Eigen::Vector3f(0, 0, 3);
  cloud.positions()[1] = Eigen::Vector3f(0, 0, 1);
  cloud.positions()[3] = Eigen::Vector3f(0, 0, 2);
  const auto s = depth_statistics::Summarize(cloud);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->valid, 3u);
  EXPECT_DOUBLE_EQ(s->median, 2.0);
  EXPECT_DOUBLE_EQ(s->min, 1.0);
  EXPECT_DOUBLE_EQ(s->max, 3.0);
  EXPECT_FALSE(depth_statistics::Summarize(percas::PointCloud(3, 1)));
}

// The plugin, by its registered name, through the testing harness.
TEST(DepthStatisticsAnnotator, DropsEmptyFramesUnlessTold) {
  percas::Cas empty;
  empty.cloud() = percas::PointCloud(4, 4);
  percas::testing::AnnotatorRunner dropping("DepthStatistics");
  EXPECT_EQ(dropping.Process(empty).code(), percas::Status::Code::kDropFrame);

  percas::testing::AnnotatorRunner keeping("DepthStatistics", "{drop_empty: false}");
  EXPECT_TRUE(keeping.Process(empty).ok());
  EXPECT_TRUE(empty.scene_annotations().empty());
}

// Read typed through the plugin's header.
TEST(DepthStatisticsAnnotator, WritesTheDepthRangeTyped) {
  percas::Cas cas;
  cas.cloud() = percas::PointCloud(3, 1);
  for (int i = 0; i < 3; ++i) cas.cloud()->positions()[i] = Eigen::Vector3f(0, 0, 1.0f + static_cast<float>(i));
  percas::testing::AnnotatorRunner runner("DepthStatistics");
  ASSERT_TRUE(runner.Process(cas).ok());
  const auto stats = cas.Select<depth_statistics::DepthStats>();
  ASSERT_EQ(stats.size(), 1u);
  EXPECT_DOUBLE_EQ(stats[0]->median_depth, 2.0);
  EXPECT_DOUBLE_EQ(stats[0]->max_depth, 3.0);
}
