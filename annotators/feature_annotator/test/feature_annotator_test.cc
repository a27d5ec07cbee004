#include <gtest/gtest.h>

#include <opencv2/features2d.hpp>
#include <random>

#include "feature_annotator/keypoint_extraction.h"
#include "percas/testing/annotator_runner.h"
#include "common/test/single_object_scene.h"
#include "support/test_support.h"

namespace percas::annotators {
namespace {

// A random block texture: many corners, no repeated structure.
cv::Mat Texture(int width, int height, std::uint32_t seed) {
  std::mt19937 rng(seed);
  cv::Mat grey(height, width, CV_8U);
  for (int by = 0; by < height; by += 6) {
    for (int bx = 0; bx < width; bx += 6) {
      grey(cv::Rect(bx, by, std::min(6, width - bx), std::min(6, height - by))).setTo(static_cast<int>(rng() % 256));
    }
  }
  return grey;
}

std::vector<int> RectanglePixels(int width, cv::Rect rect) {
  std::vector<int> pixels;
  for (int y = rect.y; y < rect.y + rect.height; ++y) {
    for (int x = rect.x; x < rect.x + rect.width; ++x) pixels.push_back(y * width + x);
  }
  return pixels;
}

TEST(KeypointExtraction, KeypointsLieOnTheRegionAndFollowItWhenItMoves) {
  const cv::Mat image = Texture(640, 480, 7);
  const cv::Rect region(200, 150, 120, 90);
  KeypointExtractor orb({});
  const KeypointSet first = orb.Extract(image, RectanglePixels(640, region));
  ASSERT_GE(first.count, 50);
  EXPECT_LE(first.count, 150);
  EXPECT_EQ(first.descriptor_bytes, 32);
  for (int i = 0; i < first.count; ++i) {
    const float x = first.keypoints[i * 5], y = first.keypoints[i * 5 + 1];
    EXPECT_GE(x, region.x - 0.5f);
    EXPECT_LT(x, region.x + region.width + 0.5f);
    EXPECT_GE(y, region.y - 0.5f);
    EXPECT_LT(y, region.y + region.height + 0.5f);
  }
  // The same texture 37 px right and 21 px down: descriptors match and the
  // matched keypoints are displaced by exactly that shift.
  cv::Mat shifted = cv::Mat::zeros(image.size(), CV_8U);
  image(cv::Rect(0, 0, 640 - 37, 480 - 21)).copyTo(shifted(cv::Rect(37, 21, 640 - 37, 480 - 21)));
  const KeypointSet second = orb.Extract(shifted, RectanglePixels(640, region + cv::Point(37, 21)));
  ASSERT_GE(second.count, 50);
  const cv::Mat a(first.count, 32, CV_8U, const_cast<std::uint8_t*>(first.descriptors.data()));
  const cv::Mat b(second.count, 32, CV_8U, const_cast<std::uint8_t*>(second.descriptors.data()));
  std::vector<cv::DMatch> matches;
  cv::BFMatcher(cv::NORM_HAMMING, true).match(a, b, matches);
  int consistent = 0;
  for (const auto& m : matches) {
    const float dx = second.keypoints[m.trainIdx * 5] - first.keypoints[m.queryIdx * 5];
    const float dy = second.keypoints[m.trainIdx * 5 + 1] - first.keypoints[m.queryIdx * 5 + 1];
    consistent += std::abs(dx - 37) < 1.5f && std::abs(dy - 21) < 1.5f;
  }
  EXPECT_GE(consistent, 0.8 * first.count) << consistent << " of " << first.count;
}

TEST(KeypointExtraction, UniformRegionHasNoKeypointsAndBriskHas64ByteDescriptors) {
  const cv::Mat flat(240, 320, CV_8U, cv::Scalar(128));
  KeypointExtractor orb({});
  EXPECT_EQ(orb.Extract(flat, RectanglePixels(320, {100, 80, 60, 60})).count, 0);
  KeypointOptions options;
  options.detector = KeypointDetector::kBrisk;
  options.max_keypoints = 40;
  const KeypointSet brisk = KeypointExtractor(options).Extract(Texture(320, 240, 3), RectanglePixels(320, {60, 50, 150, 120}));
  EXPECT_EQ(brisk.count, 40);  // more were found; the strongest 40 kept
  EXPECT_EQ(brisk.descriptor_bytes, 64);
  for (int i = 1; i < brisk.count; ++i) EXPECT_LE(brisk.keypoints[i * 5 + 4], brisk.keypoints[(i - 1) * 5 + 4]);
}

TEST(FeatureAnnotator, DescribesATexturedBoxFromTheOrganizedCloudsColours) {
  Cas cas = test::SegmentedSingleObject(ShapeName::kBox, {0.16, 0.1, 0.15}, 51);
  ASSERT_EQ(cas.hypotheses().size(), 1u);
  // The generator paints objects in one colour; print a texture on the cloud.
  const cv::Mat texture = Texture(cas.cloud()->width(), cas.cloud()->height(), 9);
  for (std::size_t i = 0; i < cas.cloud()->size(); ++i) {
    const std::uint8_t g = texture.data[i];
    cas.cloud()->colors()[i] = {g, g, g};
  }
  testing::AnnotatorRunner features("FeatureAnnotator", "{max_keypoints: 60}");
  ASSERT_TRUE(features.Process(cas).ok());
  const auto* found = cas.hypotheses().front().Find<ImageFeatures>();
  ASSERT_NE(found, nullptr);  // the box's edges and corners have keypoints
  ASSERT_EQ(found->keypoints.shape().size(), 2u);
  const auto n = found->keypoints.shape()[0];
  EXPECT_GE(n, 10);
  EXPECT_LE(n, 60);
  EXPECT_EQ(found->descriptors.shape(), (std::vector<std::int64_t>{n, 32}));
  const Roi roi = cas.hypotheses().front().roi();
  const float* k = found->keypoints.data<float>();
  for (std::int64_t i = 0; i < n; ++i) {
    EXPECT_GE(k[i * 5], roi.x - 1.f);
    EXPECT_LE(k[i * 5], roi.x + roi.width + 1.f);
    EXPECT_GE(k[i * 5 + 1], roi.y - 1.f);
    EXPECT_LE(k[i * 5 + 1], roi.y + roi.height + 1.f);
  }
}

TEST(FeatureAnnotator, RejectsAnUnknownDetector) {
  EXPECT_THROW(
      {
        try {
          testing::AnnotatorRunner bad("FeatureAnnotator", "{detector: sift}");
        } catch (const ConfigError& e) {
          EXPECT_NE(std::string(e.what()).find("sift"), std::string::npos) << e.what();
          throw;
        }
      },
      ConfigError);
}

}  // namespace
}  // namespace percas::annotators
