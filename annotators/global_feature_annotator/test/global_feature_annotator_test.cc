#include <gtest/gtest.h>

#include <numeric>

#include "global_feature_annotator/global_descriptors.h"
#include "percas/testing/annotator_runner.h"
#include "common/test/single_object_scene.h"
#include "support/test_support.h"

namespace percas::annotators {
namespace {

using test::SegmentedSingleObject;

std::vector<float> DescriptorOf(ShapeName shape, const Eigen::Vector3d& dims, std::uint64_t seed,
                                GlobalDescriptorMethod method) {
  const Cas cas = SegmentedSingleObject(shape, dims, seed);
  EXPECT_EQ(cas.hypotheses().size(), 1u);
  GlobalDescriptorOptions options;
  options.method = method;
  return ComputeGlobalDescriptor(*cas.cloud(), cas.hypotheses().front().indices(), options);
}

class GlobalDescriptorMethods : public ::testing::TestWithParam<GlobalDescriptorMethod> {};

TEST_P(GlobalDescriptorMethods, SameShapeIsCloserThanAnotherShape) {
  const auto method = GetParam();
  const auto can_a = DescriptorOf(ShapeName::kCylinder, {0.08, 0.08, 0.16}, 61, method);
  const auto can_b = DescriptorOf(ShapeName::kCylinder, {0.08, 0.08, 0.16}, 62, method);  // another view
  const auto box = DescriptorOf(ShapeName::kBox, {0.2, 0.12, 0.06}, 61, method);
  ASSERT_EQ(can_a.size(), static_cast<std::size_t>(DescriptorBins(method)));
  EXPECT_NEAR(std::accumulate(can_a.begin(), can_a.end(), 0.0), 1.0, 1e-4);
  const float same = HistogramDistance(can_a, can_b);
  const float other = HistogramDistance(can_a, box);
  EXPECT_LT(same, other) << "can–can " << same << ", can–box " << other;
  EXPECT_FLOAT_EQ(HistogramDistance(box, box), 0.f);
}

INSTANTIATE_TEST_SUITE_P(VfhAndEsf, GlobalDescriptorMethods,
                         ::testing::Values(GlobalDescriptorMethod::kVfh, GlobalDescriptorMethod::kEsf));

TEST(GlobalDescriptors, TooFewPointsGiveNoDescriptorAndVfhNeedsNormals) {
  PointCloud cloud;
  cloud.positions() = {{0, 0, 1}, {0.01f, 0, 1}, {0, 0.01f, 1}};
  EXPECT_TRUE(ComputeGlobalDescriptor(cloud, {0, 1, 2}, {GlobalDescriptorMethod::kEsf, 100}).empty());
  EXPECT_THROW(ComputeGlobalDescriptor(cloud, {0, 1, 2}, {}), std::invalid_argument);
}

TEST(GlobalFeatureAnnotator, AnnotatesEachHypothesisWithA308BinVfh) {
  Cas cas = SegmentedSingleObject(ShapeName::kSphere, {0.12, 0.12, 0.12}, 63);
  testing::AnnotatorRunner global("GlobalFeatureAnnotator", "{max_points: 500}");
  ASSERT_TRUE(global.Process(cas).ok());
  const auto* d = cas.hypotheses().front().Find<GlobalDescriptor>();
  ASSERT_NE(d, nullptr);
  EXPECT_EQ(d->method, GlobalDescriptorMethod::kVfh);
  EXPECT_EQ(d->histogram.shape(), (std::vector<std::int64_t>{308}));
  EXPECT_EQ(d->histogram.dtype(), ScalarType::kFloat32);
}

}  // namespace
}  // namespace percas::annotators
