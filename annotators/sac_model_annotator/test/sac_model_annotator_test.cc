#include <gtest/gtest.h>

#include "percas/testing/annotator_runner.h"
#include "percas/typesystem/plane.h"
#include "sac_model_annotator/primitive_fitting.h"
#include "common/test/single_object_scene.h"
#include "support/test_support.h"

namespace percas::annotators {
namespace {

using test::SegmentedSingleObject;

Eigen::Vector3f Up(const Cas& cas) {
  for (const auto* p : cas.Select<Plane>()) {
    if (p->role == PlaneRole::kSupport) return p->coefficients.head<3>();
  }
  return Eigen::Vector3f::Zero();
}

TEST(PrimitiveFitting, SphereFitsASphereNotACylinder) {
  const Cas sphere = SegmentedSingleObject(ShapeName::kSphere, {0.12, 0.12, 0.12}, 41);
  const auto fit = FitSphere(*sphere.cloud(), sphere.hypotheses().front().indices(), {});
  ASSERT_TRUE(fit);
  EXPECT_GT(fit->inlier_ratio, 0.8f);
  EXPECT_NEAR(fit->radius, 0.06f, 0.006f);
  const Cas can = SegmentedSingleObject(ShapeName::kCylinder, {0.09, 0.09, 0.15}, 41);
  const auto wrong = FitSphere(*can.cloud(), can.hypotheses().front().indices(), {});
  EXPECT_TRUE(!wrong || wrong->inlier_ratio < 0.6f);
}

TEST(PrimitiveFitting, UprightCylinderWithRadiusAndAxis) {
  const Cas can = SegmentedSingleObject(ShapeName::kCylinder, {0.09, 0.09, 0.15}, 42);
  const Eigen::Vector3f up = Up(can);
  const auto fit = FitCylinder(*can.cloud(), can.hypotheses().front().indices(), up, {});
  ASSERT_TRUE(fit);
  EXPECT_GT(fit->inlier_ratio, 0.6f);
  EXPECT_NEAR(fit->radius, 0.045f, 0.006f);
  EXPECT_GT(std::abs(fit->axis.dot(up)), 0.96f);
}

TEST(SacModelAnnotator, OnlyRoundFootprintsAreFitted) {
  Cas box = SegmentedSingleObject(ShapeName::kBox, {0.16, 0.1, 0.15}, 43);
  testing::AnnotatorRunner footprint("PrimitiveShapeAnnotator");
  testing::AnnotatorRunner sac("SacModelAnnotator");
  ASSERT_TRUE(footprint.Process(box).ok());
  ASSERT_TRUE(sac.Process(box).ok());
  EXPECT_TRUE(box.hypotheses().front().Select<PrimitiveFit>().empty());
  Cas can = SegmentedSingleObject(ShapeName::kCylinder, {0.09, 0.09, 0.15}, 43);
  ASSERT_TRUE(footprint.Process(can).ok());
  ASSERT_TRUE(sac.Process(can).ok());
  EXPECT_EQ(can.hypotheses().front().Select<PrimitiveFit>().size(), 2u);  // sphere and cylinder tried
}

}  // namespace
}  // namespace percas::annotators
