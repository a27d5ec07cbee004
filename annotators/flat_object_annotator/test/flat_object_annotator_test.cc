#include <gtest/gtest.h>

#include <random>

#include "flat_object_annotator/flat_detection.h"
#include "percas/testing/annotator_runner.h"
#include "percas/synth/scene_generator.h"
#include "support/test_support.h"

namespace percas::annotators {
namespace {

// A 160 × 120 table 1 m in front of the camera, facing it, with the
// colour color_at(u, v) at each pixel; kTableHull is its hull.
template <class ColorAt>
PointCloud TableCloud(ColorAt color_at) {
  const int w = 160, h = 120;
  PointCloud cloud(w, h);
  cloud.colors().resize(cloud.size());
  cloud.EnableNormals();
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * w + u;
      cloud.positions()[i] = {(u - w / 2) / 150.f, (v - h / 2) / 150.f, 1.f};
      cloud.normals()[i] = {0, 0, -1};
      cloud.colors()[i] = color_at(u, v);
    }
  }
  return cloud;
}
const Eigen::Vector4f kTablePlane(0, 0, -1, 1);
const std::vector<Eigen::Vector3f> kTableHull = {
    {-0.6f, -0.45f, 1}, {0.6f, -0.45f, 1}, {0.6f, 0.45f, 1}, {-0.6f, 0.45f, 1}};

// A table printed with a random black-and-white block pattern, 1 m below
// the camera, with one yellow sheet on it: the pattern is the table's own
// texture, the sheet is the only object.
TEST(FlatDetection, TextureOfThePlaneIsNotAnObject) {
  const int w = 160, h = 120;
  std::mt19937 rng(3);
  std::vector<int> dark(static_cast<std::size_t>((w / 8 + 1) * (h / 8 + 1)));
  for (auto& d : dark) d = static_cast<int>(rng() % 3 == 0);
  const PointCloud cloud = TableCloud([&](int u, int v) {
    const bool sheet = u >= 60 && u < 90 && v >= 50 && v < 70;
    const std::uint8_t g = dark[static_cast<std::size_t>((v / 8) * (w / 8 + 1) + u / 8)] ? 25 : 235;
    return sheet ? Rgb{225, 210, 40} : Rgb{g, g, g};
  });
  const auto objects = DetectFlatObjects(cloud, kTablePlane, kTableHull, {}, {});
  ASSERT_EQ(objects.size(), 1u);
  EXPECT_EQ(objects[0].size(), 30u * 20u);
  FlatObjectOptions no_texture_test;
  no_texture_test.max_plane_share = 1.f;
  EXPECT_GT(DetectFlatObjects(cloud, kTablePlane, kTableHull, {}, no_texture_test).size(), 3u);
}

// A beige table with a shadow (the table's colour at 55 % brightness, as at
// the foot of a box) and a dark blue sheet of the same brightness: only the
// sheet is an object.
TEST(FlatDetection, ShadowOnThePlaneIsNotAnObject) {
  std::mt19937 rng(5);
  std::normal_distribution<float> noise(0.f, 3.f);
  const Eigen::Vector3f table(200, 175, 150);
  const PointCloud cloud = TableCloud([&](int u, int v) {
    const bool shadow = u >= 20 && u < 60 && v >= 30 && v < 60;
    const bool sheet = u >= 100 && u < 130 && v >= 60 && v < 80;
    const Eigen::Vector3f c = sheet ? Eigen::Vector3f(60, 80, 150) : shadow ? 0.55f * table : table;
    Rgb rgb;
    for (int ch = 0; ch < 3; ++ch) rgb[ch] = static_cast<std::uint8_t>(std::clamp(c[ch] + noise(rng), 0.f, 255.f));
    return rgb;
  });
  const auto objects = DetectFlatObjects(cloud, kTablePlane, kTableHull, {}, {});
  ASSERT_EQ(objects.size(), 1u);
  EXPECT_EQ(objects[0].size(), 30u * 20u);
  FlatObjectOptions no_shadow_test;
  no_shadow_test.min_shadow_brightness = 1.f;
  EXPECT_EQ(DetectFlatObjects(cloud, kTablePlane, kTableHull, {}, no_shadow_test).size(), 2u);
}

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
