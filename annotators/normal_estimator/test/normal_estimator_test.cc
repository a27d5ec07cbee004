#include <gtest/gtest.h>

#include <limits>
#include <numbers>

#include "normal_estimator/normal_estimation.h"
#include "percas/testing/annotator_runner.h"
#include "percas/synth/scene_generator.h"
#include "support/test_support.h"

namespace percas::annotators {
namespace {

// A plane tilted 30° about x, 1.5 m ahead: every normal is known.
PointCloud TiltedPlane(int width, int height) {
  PointCloud cloud(width, height);
  const float angle = 0.5235988f;
  const Eigen::Vector3f n(0.f, std::sin(angle), -std::cos(angle));  // towards the camera
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const Eigen::Vector3f ray((u - width / 2.f) / 300.f, (v - height / 2.f) / 300.f, 1.f);
      const float t = -(-1.5f * std::cos(angle)) / n.dot(ray) * -1.f;  // n·p + d = 0, d = 1.5 cos
      cloud.positions()[static_cast<std::size_t>(v) * width + u] = ray * std::abs(t);
    }
  }
  return cloud;
}

double MeanAngleDeg(const PointCloud& cloud, const Eigen::Vector3f& expected) {
  double sum = 0;
  int n = 0;
  for (const auto& normal : cloud.normals()) {
    if (!normal.allFinite()) continue;
    sum += std::acos(std::clamp(static_cast<double>(normal.dot(expected)), -1.0, 1.0));
    ++n;
  }
  return n ? sum / n * 180.0 / std::numbers::pi : 180.0;
}

TEST(NormalEstimation, OrganizedPlaneNormalsPointToTheSensor) {
  PointCloud cloud = TiltedPlane(80, 60);
  EstimateNormals(cloud, {});
  ASSERT_TRUE(cloud.has_normals());
  const float angle = 0.5235988f;
  EXPECT_LT(MeanAngleDeg(cloud, Eigen::Vector3f(0.f, std::sin(angle), -std::cos(angle))), 1.0);
  std::size_t finite = 0;
  for (const auto& n : cloud.normals()) finite += n.allFinite();
  EXPECT_GT(finite, cloud.size() * 8 / 10);
}

// Median angle (degrees) to the true normal on the table and floor of a
// generated scene, and how many of those pixels got a normal.
struct TableNormalError {
  double median_deg = 180;
  std::size_t finite = 0;
};
TableNormalError TableAndFloorError(const synth::RenderedFrame& frame, const PointCloud& cloud) {
  const Eigen::Vector3f up = (frame.spec.camera_to_world.linear().transpose() * Eigen::Vector3d::UnitZ()).cast<float>();
  std::vector<double> angles;
  TableNormalError out;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const auto label = reinterpret_cast<const std::uint16_t*>(frame.labels.data())[i];
    if (label != synth::kTableLabel && label != synth::kFloorLabel) continue;
    const auto& n = cloud.normals()[i];
    if (!n.allFinite()) continue;
    ++out.finite;
    angles.push_back(std::acos(std::clamp(n.dot(up), -1.f, 1.f)) * 57.29578);
  }
  if (angles.empty()) return out;
  std::nth_element(angles.begin(), angles.begin() + angles.size() / 2, angles.end());
  out.median_deg = angles[angles.size() / 2];
  return out;
}

TEST(NormalEstimation, BoxGradientIsAsAccurateAsPclOnAGeneratedScene) {
  for (std::uint64_t seed : {81, 82}) {
    const synth::RenderedFrame frame = synth::Render(synth::RandomScene(seed));
    PointCloud ours = frame.cloud, pcl = frame.cloud;
    EstimateNormals(ours, {});
    NormalEstimationOptions options;
    options.organized_method = OrganizedNormalMethod::kPcl;
    EstimateNormals(pcl, options);
    const auto ours_error = TableAndFloorError(frame, ours), pcl_error = TableAndFloorError(frame, pcl);
    EXPECT_LT(ours_error.median_deg, 6.0) << "seed " << seed;
    EXPECT_LT(ours_error.median_deg, pcl_error.median_deg * 1.15) << "seed " << seed << ", PCL " << pcl_error.median_deg;
    EXPECT_GT(ours_error.finite, pcl_error.finite * 9 / 10) << "seed " << seed;
  }
}

TEST(NormalEstimation, WindowsStopAtDepthEdges) {
  // Two fronto-parallel planes, 1.0 m (left half) and 1.5 m (right half):
  // every finite normal is (0, 0, -1); none is tilted by mixing across the step.
  PointCloud cloud(60, 40);
  for (int v = 0; v < 40; ++v) {
    for (int u = 0; u < 60; ++u) {
      const float z = u < 30 ? 1.0f : 1.5f;
      cloud.positions()[static_cast<std::size_t>(v) * 60 + u] = {(u - 30) / 300.f * z, (v - 20) / 300.f * z, z};
    }
  }
  EstimateNormals(cloud, {});
  int finite = 0;
  for (const auto& n : cloud.normals()) {
    if (!n.allFinite()) continue;
    ++finite;
    EXPECT_NEAR(n.z(), -1.f, 1e-4f);
  }
  EXPECT_GT(finite, 60 * 40 * 3 / 4);
  EXPECT_FALSE(cloud.normals()[20 * 60 + 29].allFinite());  // on the edge itself
}

TEST(NormalEstimation, UnorganizedUsesNeighbours) {
  const PointCloud organized = TiltedPlane(40, 30);
  PointCloud cloud(static_cast<int>(organized.size()), 1);
  cloud.positions() = organized.positions();
  cloud.positions()[7] = Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
  EstimateNormals(cloud, {});
  const float angle = 0.5235988f;
  EXPECT_LT(MeanAngleDeg(cloud, Eigen::Vector3f(0.f, std::sin(angle), -std::cos(angle))), 1.0);
  EXPECT_FALSE(cloud.normals()[7].allFinite());
  ASSERT_NE(cloud.FindAttribute("curvature"), nullptr);
  EXPECT_LT((*cloud.FindAttribute("curvature"))[100], 1e-4f);  // a plane is flat
}

// Valid floats near FLT_MAX made FLANN abort the process; they get no
// normal, and the rest of the cloud its normals.
TEST(NormalEstimation, CoordinatesNearFloatMaxGetNoNormalAndDoNotAbort) {
  const PointCloud organized = TiltedPlane(40, 30);
  PointCloud cloud(static_cast<int>(organized.size()), 1);
  cloud.positions() = organized.positions();
  const float huge = std::numeric_limits<float>::max();
  cloud.positions()[3] = Eigen::Vector3f(huge, -huge, huge);
  cloud.positions()[9] = Eigen::Vector3f(0.1f, 0.2f, 0.9f * huge);
  EstimateNormals(cloud, {});
  EXPECT_FALSE(cloud.normals()[3].allFinite());
  EXPECT_FALSE(cloud.normals()[9].allFinite());
  const float angle = 0.5235988f;
  EXPECT_LT(MeanAngleDeg(cloud, Eigen::Vector3f(0.f, std::sin(angle), -std::cos(angle))), 1.0);
}

TEST(NormalEstimatorAnnotator, WritesNormalsThroughTheHarness) {
  testing::AnnotatorRunner runner("NormalEstimator", "{smoothing_size: 5}");
  Cas cas = test::MakeCas(TiltedPlane(64, 48));
  ASSERT_TRUE(runner.Process(cas).ok());
  EXPECT_TRUE(cas.HasView(View::kNormals));
  EXPECT_EQ(cas.cloud()->FindAttribute("curvature"), nullptr);  // undefined for integral images
}

}  // namespace
}  // namespace percas::annotators
