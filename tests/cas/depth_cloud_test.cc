#include "percas/cas/depth_cloud.h"

#include <gtest/gtest.h>

#include <cmath>

#include "percas/error.h"

namespace percas {
namespace {

CameraIntrinsics SmallCamera() {
  CameraIntrinsics k;
  k.width = 4;
  k.height = 3;
  k.fx = 2.0;
  k.fy = 4.0;
  k.cx = 1.5;
  k.cy = 1.0;
  k.depth_scale = 0.001;
  return k;
}

TEST(CloudFromDepth, BackProjectsEveryMeasuredPixelAndLeavesTheRestNaN) {
  const CameraIntrinsics k = SmallCamera();
  Image depth(4, 3, PixelFormat::kMono16);
  depth.row<std::uint16_t>(2)[3] = 2000;  // (u, v) = (3, 2) at 2 m
  depth.row<std::uint16_t>(0)[0] = 500;
  const PointCloud cloud = CloudFromDepth(depth, k);
  ASSERT_EQ(cloud.width(), 4);
  ASSERT_EQ(cloud.height(), 3);
  const Eigen::Vector3f p = cloud.positions()[2 * 4 + 3];
  EXPECT_FLOAT_EQ(p.x(), (3 - 1.5f) * 2.0f / 2.0f);
  EXPECT_FLOAT_EQ(p.y(), (2 - 1.0f) * 2.0f / 4.0f);
  EXPECT_FLOAT_EQ(p.z(), 2.0f);
  EXPECT_FLOAT_EQ(cloud.positions()[0].x(), -1.5f * 0.5f / 2.0f);
  EXPECT_EQ(cloud.CountValid(), 2u);
  EXPECT_TRUE(std::isnan(cloud.positions()[1].z()));
  EXPECT_TRUE(PositionsMatchDepth(cloud.positions(), depth, k));

  auto moved = cloud.positions();
  moved[11].z() = std::nextafter(moved[11].z(), 3.0f);  // one ulp
  EXPECT_FALSE(PositionsMatchDepth(moved, depth, k));
  auto filled = cloud.positions();
  filled[1] = Eigen::Vector3f(0, 0, 1);  // a point where the image has none
  EXPECT_FALSE(PositionsMatchDepth(filled, depth, k));
}

TEST(CloudFromDepth, ImagesOfAnotherSizeOrFormatAreErrors) {
  const CameraIntrinsics k = SmallCamera();
  try {
    CloudFromDepth(Image(5, 3, PixelFormat::kMono16), k);
    FAIL() << "a 5x3 depth image for a 4x3 camera";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "depth image is 5x3 but the intrinsics are 4x3");
  }
  EXPECT_THROW(CloudFromDepth(Image(4, 3, PixelFormat::kRgb8), k), Error);
  EXPECT_FALSE(PositionsMatchDepth(std::vector<Eigen::Vector3f>(12), Image(4, 3, PixelFormat::kRgb8), k));
}

TEST(ColorsFromImage, CopiesPixelsAndDetectsAnyDifference) {
  Image color(4, 3, PixelFormat::kRgb8);
  for (std::size_t i = 0; i < color.byte_size(); ++i) color.data()[i] = static_cast<std::uint8_t>(3 * i);
  std::vector<Rgb> colors;
  ColorsFromImage(color, colors);
  ASSERT_EQ(colors.size(), 12u);
  EXPECT_EQ(colors[5], (Rgb{45, 48, 51}));
  EXPECT_TRUE(ColorsMatchImage(colors, color));
  colors[11][2] ^= 1;
  EXPECT_FALSE(ColorsMatchImage(colors, color));
  EXPECT_FALSE(ColorsMatchImage(std::vector<Rgb>(11), color));
}

}  // namespace
}  // namespace percas
