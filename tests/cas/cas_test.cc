#include <gtest/gtest.h>

#include <type_traits>

#include "percas/cas/cas.h"
#include "percas/error.h"
#include "percas/memory/opaque_feature_structure.h"
#include "percas/typesystem/plane.h"
#include "percas/typesystem/shape_label.h"
#include "support/test_support.h"

namespace percas {
namespace {

static_assert(!std::is_copy_constructible_v<Cas>, "a CAS is never copied implicitly");
static_assert(std::is_nothrow_move_constructible_v<Cas>);

TEST(Cas, AnnotationsRecordProducerConfidenceAndUniqueIds) {
  Cas cas;
  cas.set_producer("planes");
  Plane plane;
  plane.coefficients = Eigen::Vector4f(0, -1, 0, 0.4f);
  cas.Annotate(plane, 0.9f);
  const FsRef plane_ref = cas.LastAnnotationRef();

  Hypothesis& h = cas.AddHypothesis({1, 2, 3}, Roi{4, 5, 6, 7});
  cas.set_producer("shapes");
  cas.Annotate(h, ShapeLabel{}, 0.25f);
  ShapeLabel box;
  box.shape = ShapeName::kBox;
  cas.Annotate(h, box, 0.75f);

  ASSERT_EQ(cas.Select<Plane>().size(), 1u);
  EXPECT_FLOAT_EQ(cas.Select<Plane>()[0]->coefficients[3], 0.4f);
  EXPECT_TRUE(cas.Select<ShapeLabel>().empty());  // scene and hypotheses are separate
  ASSERT_EQ(h.Select<ShapeLabel>().size(), 2u);
  EXPECT_EQ(h.Find<ShapeLabel>()->shape, ShapeName::kBox);  // Find: the latest
  EXPECT_EQ(h.Find<Plane>(), nullptr);

  const Annotation* found = cas.Find(plane_ref);
  ASSERT_NE(found, nullptr);
  EXPECT_EQ(found->annotator, "planes");
  EXPECT_FLOAT_EQ(found->confidence, 0.9f);
  EXPECT_EQ(h.annotations()[1].annotator, "shapes");
  EXPECT_FLOAT_EQ(h.annotations()[1].confidence, 0.75f);
  EXPECT_NE(h.annotations()[0].id, h.annotations()[1].id);
  EXPECT_EQ(cas.Find(FsRef{}), nullptr);
  EXPECT_EQ(cas.Find(FsRef{999}), nullptr);
}

// A structure of the same name but another layout (kept opaque by a memory,
// or made by a plugin built against an older header) is not read as T.
TEST(Cas, TypedAccessChecksTheTypeVersionNotOnlyTheName) {
  Cas cas;
  Hypothesis& h = cas.AddHypothesis({1, 2, 3}, Roi{});
  ShapeLabel box;
  box.shape = ShapeName::kBox;
  cas.Annotate(h, box, 0.9f);
  auto opaque = [](std::string_view name, int version) -> std::unique_ptr<FeatureStructure> {
    return std::make_unique<OpaqueFeatureStructure>(std::string(name), version, std::vector<std::uint8_t>{5, 0, 0, 0, 0});
  };
  cas.Annotate(opaque(ShapeLabel::kTypeName, ShapeLabel::kTypeVersion + 1), 0.5f, &h);
  ASSERT_NE(h.Find<ShapeLabel>(), nullptr);
  EXPECT_EQ(h.Find<ShapeLabel>()->shape, ShapeName::kBox);  // the newer opaque one is skipped
  EXPECT_EQ(h.Select<ShapeLabel>().size(), 1u);
  cas.Annotate(opaque(Plane::kTypeName, Plane::kTypeVersion + 1), 1.f);
  EXPECT_TRUE(cas.Select<Plane>().empty());
  EXPECT_EQ(cas.scene_annotations().size(), 1u);
}

TEST(Cas, HypothesesKeepIdsIndicesAndStableReferences) {
  Cas cas;
  Hypothesis& first = cas.AddHypothesis({10, 11}, Roi{1, 2, 3, 4});
  for (int i = 0; i < 100; ++i) cas.AddHypothesis({i}, Roi{});
  EXPECT_EQ(first.id(), "h0");  // still valid after many additions
  EXPECT_EQ(first.indices(), (std::vector<int>{10, 11}));
  EXPECT_EQ(first.roi(), (Roi{1, 2, 3, 4}));
  EXPECT_EQ(cas.hypotheses().back().id(), "h100");
}

TEST(Cas, ViewsAndMove) {
  Cas cas = test::MakeCas(test::MakePlaneCloud(8, 6, 1.0f, 4), 7, "a.pcd");
  EXPECT_TRUE(cas.HasView(View::kCloud));
  EXPECT_FALSE(cas.HasView(View::kNormals));
  EXPECT_FALSE(cas.HasView(View::kCameraPose));
  cas.RequireCloud().EnableNormals();
  EXPECT_TRUE(cas.HasView(View::kNormals));
  EXPECT_EQ(cas.RequireCloud().CountValid(), 48u - 12u);

  Cas moved = std::move(cas);
  EXPECT_EQ(moved.frame_index(), 7u);
  EXPECT_EQ(moved.RequireCloud().width(), 8);
  EXPECT_TRUE(moved.RequireCloud().organized());

  Cas empty;
  empty.set_source("nothing.pcd");
  try {
    empty.RequireCloud();
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "frame 0 (nothing.pcd) has no point cloud");
  }
}

TEST(PointCloud, ResizeKeepsEveryAttributeInStep) {
  PointCloud cloud(4, 3);
  cloud.EnableLabels()[5] = 9;
  cloud.Attribute("curvature")[2] = 0.5f;
  cloud.Resize(5, 4);
  EXPECT_EQ(cloud.size(), 20u);
  EXPECT_EQ(cloud.labels().size(), 20u);
  EXPECT_EQ(cloud.FindAttribute("curvature")->size(), 20u);
  EXPECT_EQ(cloud.labels()[5], 9u);
  EXPECT_FALSE(cloud.has_colors());
  EXPECT_EQ(cloud.CountValid(), 0u);  // new points are NaN, not origin
  EXPECT_EQ(cloud.FindAttribute("missing"), nullptr);
}

}  // namespace
}  // namespace percas
