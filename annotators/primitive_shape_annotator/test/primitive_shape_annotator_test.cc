#include <gtest/gtest.h>

#include "primitive_shape_annotator/footprint_fitting.h"
#include "percas/testing/annotator_runner.h"
#include "percas/typesystem/plane.h"
#include "common/test/single_object_scene.h"
#include "support/test_support.h"

namespace percas::annotators {
namespace {

Cas SegmentedSingleObject(ShapeName shape, Eigen::Vector3d dimensions, std::uint64_t seed) {
  // Clusters down to 4 mm, so that the flat object stays a hypothesis.
  return test::SegmentedSingleObject(shape, dimensions, seed, "{min_height: 0.004, min_points: 30}");
}

FootprintFit FitOnly(const Cas& cas) {
  const Plane* support = nullptr;
  for (const auto* p : cas.Select<Plane>()) {
    if (p->role == PlaneRole::kSupport) support = p;
  }
  EXPECT_NE(support, nullptr);
  if (!support || cas.hypotheses().empty()) return {};
  return FitFootprint(*cas.cloud(), cas.hypotheses().front().indices(), support->coefficients, {});
}

TEST(FootprintFitting, CylinderIsRoundWithItsRadius) {
  for (std::uint64_t seed : {31, 32, 33}) {
    const FootprintFit fit = FitOnly(SegmentedSingleObject(ShapeName::kCylinder, {0.09, 0.09, 0.15}, seed));
    EXPECT_EQ(fit.shape, FootprintShape::kRound) << "seed " << seed << " circle " << fit.circle_ratio
                                                 << " lines " << fit.line_ratio;
    EXPECT_NEAR(fit.radius, 0.045f, 0.008f) << "seed " << seed;
    EXPECT_NEAR(fit.height, 0.15f, 0.01f);
  }
}

TEST(FootprintFitting, BoxHasStraightSides) {
  for (std::uint64_t seed : {31, 32, 33}) {
    const FootprintFit fit = FitOnly(SegmentedSingleObject(ShapeName::kBox, {0.16, 0.1, 0.15}, seed));
    EXPECT_EQ(fit.shape, FootprintShape::kBox) << "seed " << seed << " circle " << fit.circle_ratio
                                               << " lines " << fit.line_ratio;
  }
}

TEST(FootprintFitting, ThinObjectIsFlat) {
  const FootprintFit fit = FitOnly(SegmentedSingleObject(ShapeName::kFlat, {0.2, 0.15, 0.008}, 34));
  EXPECT_EQ(fit.shape, FootprintShape::kFlat);
  EXPECT_LT(fit.height, 0.015f);
}

TEST(PrimitiveShapeAnnotator, AnnotatesFootprintsThroughTheHarness) {
  Cas cas = SegmentedSingleObject(ShapeName::kCylinder, {0.09, 0.09, 0.15}, 35);
  testing::AnnotatorRunner runner("PrimitiveShapeAnnotator");
  ASSERT_TRUE(runner.Process(cas).ok());
  ASSERT_EQ(cas.hypotheses().size(), 1u);
  const Footprint* footprint = cas.hypotheses().front().Find<Footprint>();
  ASSERT_NE(footprint, nullptr);
  EXPECT_EQ(footprint->shape, FootprintShape::kRound);
}

}  // namespace
}  // namespace percas::annotators
