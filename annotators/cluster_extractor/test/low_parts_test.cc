#include <gtest/gtest.h>

#include <random>

#include "cluster_extractor/cluster_extraction.h"
#include "cluster_extractor/low_parts.h"
#include "cluster_extractor/test/real_frame_segmentation.h"
#include "normal_estimator/normal_estimation.h"
#include "support/test_support.h"

namespace percas::annotators {
namespace {

using cluster_test::BestIou;
using cluster_test::SegmentRealFrame;

// A camera looking straight down at a table 1 m away, with a 10 cm cube
// in the middle and, just to its right, a flat surface `rise` metres above
// the table, 2.5 × 5 cm. Depth noise: `noise` metres per pixel, plus
// `wave` metres varying smoothly over 8-pixel cells, as a real sensor's
// noise is correlated between neighbouring pixels.
struct TableScene {
  PointCloud cloud{640, 480};
  Eigen::Vector4f plane{0.f, 0.f, -1.f, 1.f};  // z = 1, normal towards the camera
  std::vector<int> cube, low;                    // the points of each
};

TableScene MakeTableScene(float rise, float noise, float wave = 0.f, unsigned seed = 1) {
  TableScene s;
  std::mt19937 rng(seed);
  std::normal_distribution<float> gauss(0.f, 1.f);
  constexpr int kCell = 8, kW = 640, kH = 480;
  std::vector<float> cells((kW / kCell + 1) * (kH / kCell + 1));
  for (float& c : cells) c = wave * gauss(rng);
  auto smooth = [&](int u, int v) {
    const int cu = u / kCell, cv = v / kCell;
    const float fu = static_cast<float>(u % kCell) / kCell, fv = static_cast<float>(v % kCell) / kCell;
    auto at = [&](int x, int y) { return cells[static_cast<std::size_t>(y) * (kW / kCell + 1) + x]; };
    return (1 - fv) * ((1 - fu) * at(cu, cv) + fu * at(cu + 1, cv)) + fv * ((1 - fu) * at(cu, cv + 1) + fu * at(cu + 1, cv + 1));
  };
  const float f = 525.f, cu = 320.f, cv = 240.f;
  for (int v = 0; v < kH; ++v) {
    for (int u = 0; u < kW; ++u) {
      const float rx = (static_cast<float>(u) - cu) / f, ry = (static_cast<float>(v) - cv) / f;
      float depth = 1.f;
      const int i = v * kW + u;
      const float x = rx * 0.9f, y = ry * 0.9f;  // at the cube's top
      if (std::abs(x) < 0.05f && std::abs(y) < 0.05f) {
        depth = 0.9f;
        s.cube.push_back(i);
      } else if (rx > 0.058f && rx < 0.083f && std::abs(ry) < 0.025f) {
        depth = 1.f - rise;
        s.low.push_back(i);
      }
      depth += noise * gauss(rng) + smooth(u, v);
      s.cloud.positions()[static_cast<std::size_t>(i)] = Eigen::Vector3f(rx * depth, ry * depth, depth);
    }
  }
  EstimateNormals(s.cloud, {});
  return s;
}

double ShareFound(const std::vector<int>& found, const std::vector<int>& truth) {
  std::vector<char> in(640 * 480, 0);
  for (int i : found) in[static_cast<std::size_t>(i)] = 1;
  std::size_t shared = 0;
  for (int i : truth) shared += in[static_cast<std::size_t>(i)];
  return static_cast<double>(shared) / static_cast<double>(truth.size());
}

// 8 mm up, under the clusters' 12 mm band: averaged over 5×5 pixels the
// plane's 1.5 mm noise is far below it, so the surface stands out whole,
// and nothing of the plane does.
TEST(LowSurfaces, ASurfaceAFewMillimetresUpStandsOutOfANoisyPlane) {
  const auto scene = MakeTableScene(0.008f, 0.0015f);
  const auto found = LowSurfaces(scene.cloud, PlaneFrame(scene.plane), {scene.cube}, {});
  EXPECT_GE(ShareFound(found, scene.low), 0.8);
  EXPECT_LE(static_cast<double>(found.size()), 1.05 * static_cast<double>(scene.low.size()));
}

// Without a surface, or one 2 mm up (under min_rise: the plane itself
// could be that far off), nothing is found; nor on a plane whose noise is
// correlated over several pixels (averaging does not shrink it), where the
// spread measured in the frame raises the threshold.
TEST(LowSurfaces, ThePlaneAndItsNoiseAreNotASurface) {
  struct Case {
    float rise, noise, wave;
  };
  for (const Case& c : {Case{0.f, 0.0015f, 0.f}, Case{0.002f, 0.0015f, 0.f}, Case{0.f, 0.0005f, 0.005f}}) {
    for (unsigned seed = 1; seed <= 3; ++seed) {
      const auto scene = MakeTableScene(c.rise, c.noise, c.wave, seed);
      EXPECT_TRUE(LowSurfaces(scene.cloud, PlaneFrame(scene.plane), {scene.cube}, {}).empty())
          << "rise " << c.rise << ", noise " << c.noise << ", wave " << c.wave << ", seed " << seed;
    }
  }
}

// Real Kinect frame of mOSD (learn39): a pot standing upside down, its two
// handles (labels 50 and 52, each part of its own) 3-14 mm above the table,
// mostly under the band. They are found, and are not joined to the pot,
// whose wall meets them at a crease.
TEST(LowSurfaces, TheHandlesOfAPotUpsideDownArePartsOfTheirOwn) {
  PERCAS_REQUIRE_SHARED(path, "real/mosd-learn/learn39.pcd");
  ClusterOptions options;
  const auto with = SegmentRealFrame(path, options);
  options.low_parts = false;
  const auto without = SegmentRealFrame(path, options);
  for (std::uint32_t handle : {50u, 52u}) {
    EXPECT_GE(BestIou(with, handle), 0.5) << "handle " << handle;
    EXPECT_LT(BestIou(without, handle), 0.1) << "handle " << handle;
  }
  EXPECT_NEAR(BestIou(with, 51), BestIou(without, 51), 0.03);  // the pot
}

}  // namespace
}  // namespace percas::annotators
