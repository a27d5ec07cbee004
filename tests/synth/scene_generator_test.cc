#include <gtest/gtest.h>

#include <cstring>
#include <nlohmann/json.hpp>

#include "percas/io/pcd_source.h"
#include "percas/io/rgbd_source.h"
#include "scene_generator.h"
#include "support/test_support.h"

namespace percas::synth {
namespace {

// A camera 1 m above the table top looking straight down at one red box.
SceneSpec TopDownScene(bool noise) {
  SceneSpec spec;
  spec.seed = 3;
  spec.intrinsics = KinectIntrinsics(160, 120);
  spec.table.height = 0.75;
  ObjectSpec box;
  box.id = "o0";
  box.shape = ShapeName::kBox;
  box.color = ColorName::kRed;
  box.dimensions = Eigen::Vector3d(0.2, 0.1, 0.12);
  box.position = Eigen::Vector2d(0.0, 0.0);
  spec.objects.push_back(box);
  // Optical z along world -z, x along world x.
  spec.camera_to_world.linear() << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  spec.camera_to_world.translation() = Eigen::Vector3d(0, 0, 1.75);
  spec.noise.enabled = noise;
  return spec;
}

TEST(SceneGenerator, GeometryAndGroundTruthAgree) {
  const RenderedFrame frame = Render(TopDownScene(false));
  const int w = 160;
  const auto& cloud = frame.cloud;
  // The centre pixel sees the box top: 1.75 - (0.75 + 0.12) = 0.88 m away.
  const std::size_t centre = 60 * w + 80;
  EXPECT_NEAR(cloud.positions()[centre].z(), 0.88, 0.0011);
  EXPECT_EQ(frame.labels.row<std::uint16_t>(60)[80], kFirstObjectLabel);
  EXPECT_EQ(frame.labels.row<std::uint16_t>(30)[30], kTableLabel);
  EXPECT_NEAR(cloud.positions()[30 * w + 30].z(), 1.0, 0.0011);  // the table top
  EXPECT_EQ(frame.labels.row<std::uint16_t>(2)[2], kFloorLabel);  // beyond the table's edge
  EXPECT_NEAR(cloud.positions()[2 * w + 2].z(), 1.75, 0.0011);
  EXPECT_EQ(cloud.colors()[centre][0] > 150, true);            // red, shaded
  EXPECT_LT(cloud.colors()[centre][1], 60);

  ASSERT_EQ(frame.objects.size(), 1u);
  const ObjectTruth& truth = frame.objects[0];
  EXPECT_NEAR(truth.box_volume_litres, 2.4, 1e-9);
  EXPECT_EQ(truth.size, SizeName::kMedium);
  EXPECT_TRUE(truth.center_camera.isApprox(Eigen::Vector3d(0, 0, 0.94), 1e-9));
  // Seen from above, only the top face: the visible centroid is on it.
  EXPECT_NEAR(truth.visible_centroid_camera.z(), 0.88, 0.002);
  // Top face 0.2 × 0.1 m at 0.88 m with f = 131.25 px: about 30 × 15 px.
  EXPECT_GT(truth.visible_points, 350);
  EXPECT_LT(truth.visible_points, 600);
}

TEST(SceneGenerator, NoiseGrowsWithDepthAndDropsPixels) {
  const RenderedFrame clean = Render(TopDownScene(false));
  const RenderedFrame noisy = Render(TopDownScene(true));
  EXPECT_LT(noisy.cloud.CountValid(), clean.cloud.CountValid());
  double sq = 0;
  int n = 0;
  for (std::size_t i = 0; i < clean.cloud.size(); ++i) {
    const auto& a = clean.cloud.positions()[i];
    const auto& b = noisy.cloud.positions()[i];
    if (!a.allFinite() || !b.allFinite() || std::abs(a.z() - 1.0f) > 0.01f) continue;  // table at 1 m
    sq += (a.z() - b.z()) * (a.z() - b.z());
    ++n;
  }
  const double sigma = std::sqrt(sq / n);
  // σ(1 m) = 0.0012 + 0.0019 · 0.36 ≈ 1.9 mm, plus 1 mm quantisation.
  EXPECT_GT(sigma, 0.0012);
  EXPECT_LT(sigma, 0.0035);
}

TEST(SceneGenerator, SameSeedSameScene) {
  GeneratorOptions options;
  options.width = 96;
  options.height = 72;
  const RenderedFrame a = Render(RandomScene(42, options));
  const RenderedFrame b = Render(RandomScene(42, options));
  const RenderedFrame c = Render(RandomScene(43, options));
  ASSERT_EQ(a.color.byte_size(), b.color.byte_size());
  EXPECT_EQ(std::memcmp(a.color.data(), b.color.data(), a.color.byte_size()), 0);
  EXPECT_EQ(std::memcmp(a.depth.data(), b.depth.data(), a.depth.byte_size()), 0);
  EXPECT_NE(std::memcmp(a.depth.data(), c.depth.data(), a.depth.byte_size()), 0);
  EXPECT_GE(a.objects.size(), 2u);
  EXPECT_LE(a.objects.size(), 6u);
}

TEST(SceneGenerator, WrittenFramesReadBackThroughBothSources) {
  const auto dir = test::TempDir("synth_write");
  GeneratorOptions options;
  options.width = 128;
  options.height = 96;
  for (int i = 0; i < 2; ++i) {
    WriteFrame(dir, "scene_" + std::to_string(i), Render(RandomScene(7 + static_cast<std::uint64_t>(i), options)));
  }
  PcdSource pcd({dir + "/pcd"});
  RgbdSource rgbd(dir + "/rgbd");
  ASSERT_EQ(pcd.size(), 2u);
  ASSERT_EQ(rgbd.size(), 2u);
  const Cas a = pcd.Read(1), b = rgbd.Read(1);
  ASSERT_TRUE(a.camera_to_world() && b.camera_to_world());
  EXPECT_TRUE(a.camera_to_world()->isApprox(*b.camera_to_world(), 1e-6));
  EXPECT_EQ(a.cloud()->CountValid(), b.cloud()->CountValid());
  // The PCD holds the renderer's float points; rgbd back-projects the mm depth.
  for (std::size_t i = 0; i < a.cloud()->size(); i += 97) {
    const auto& p = a.cloud()->positions()[i];
    if (p.allFinite()) {
      EXPECT_NEAR(p.z(), b.cloud()->positions()[i].z(), 1e-5);
    }
  }
  const auto truth = nlohmann::json::parse(test::ReadTextFile(dir + "/truth/scene_1.json"));
  EXPECT_EQ(truth["seed"], 8);
  EXPECT_GE(truth["objects"].size(), 2u);
  EXPECT_TRUE(truth["objects"][0]["visible_points"].is_number_integer());
}

}  // namespace
}  // namespace percas::synth
