#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <map>
#include <numbers>
#include <set>

#include "identity_resolution/assignment.h"
#include "identity_resolution/camera_motion.h"
#include "identity_resolution/feature_motion.h"
#include "identity_resolution/identity_resolver.h"
#include "identity_resolution/identity_tracker.h"
#include "identity_resolution/view_cut.h"
#include "percas/cas/depth_cloud.h"
#include "percas/engine.h"
#include "percas/io/pcd_source.h"
#include "percas/io/rgbd_source.h"
#include "percas/memory/memory_recorder.h"
#include "percas/memory/perceptual_memory.h"

#include <bson/bson.h>
#include <sqlite3.h>
#include "percas/pipeline/pipeline_loader.h"
#include "percas/testing/annotator_runner.h"
#include "percas/typesystem/identity_aliases.h"
#include "percas/typesystem/identity_candidates.h"
#include "percas/typesystem/object_identity.h"
#include "percas/typesystem/oriented_box.h"
#include "percas/synth/scene_generator.h"
#include "support/test_support.h"

namespace percas::annotators::identity {
namespace {

TEST(SolveAssignment, FindsTheGlobalOptimumWhereGreedyFails) {
  Eigen::MatrixXd cost(2, 2);
  cost << 1, 2,
          2, 100;  // greedy takes (0, 0) first and pays 101; the optimum pays 4
  EXPECT_EQ(SolveAssignment(cost), (std::vector<int>{1, 0}));
  Eigen::MatrixXd wide(2, 3);
  wide << 5, kForbidden, 1,
          kForbidden, 2, 0.5;
  EXPECT_EQ(SolveAssignment(wide), (std::vector<int>{2, 1}));
  Eigen::MatrixXd impossible(2, 2);
  impossible << 1, kForbidden,
                2, kForbidden;
  EXPECT_THROW(SolveAssignment(impossible), std::invalid_argument);
}

// A 10 x 10 pixel view at 1 m before a table 1.2 m away, in a 40 x 30
// organized cloud; `beside` fills the columns right of it at that depth.
struct CutScene {
  PointCloud cloud{40, 30};
  std::vector<int> view;
  CutScene() {
    for (int v = 0; v < 30; ++v) {
      for (int u = 0; u < 40; ++u) At(u, v) = Eigen::Vector3f(0.01f * u, 0.01f * v, 1.2f);
    }
    for (int v = 8; v < 18; ++v) {
      for (int u = 10; u < 20; ++u) {
        At(u, v).z() = 1.0f;
        view.push_back(v * 40 + u);
      }
    }
  }
  Eigen::Vector3f& At(int u, int v) { return cloud.positions()[static_cast<std::size_t>(v * 40 + u)]; }
  void Beside(int from, int to, float z) {
    for (int v = 8; v < 18; ++v) {
      for (int u = from; u < to; ++u) At(u, v).z() = z;
    }
  }
  void Rows(int from, int to, float z) {  // above or below it
    for (int v = from; v < to; ++v) {
      for (int u = 10; u < 20; ++u) At(u, v).z() = z;
    }
  }
};

TEST(CutOf, AViewBorderedByANearerSurfaceIsOccludedOneBesideFartherOnesIsWhole) {
  CutScene plain;
  EXPECT_FALSE(CutOf(plain.cloud, plain.view).cut());
  CutScene hidden;
  hidden.Beside(20, 26, 0.8f);  // a box in front, covering its right side
  EXPECT_TRUE(CutOf(hidden.cloud, hidden.view).occluded);
  EXPECT_FALSE(CutOf(hidden.cloud, hidden.view).truncated);
  // The sensor's shadow between the two (no measurement) does not hide it.
  CutScene shadowed;
  shadowed.Beside(20, 26, 0.8f);
  for (int v = 8; v < 18; ++v) {
    shadowed.At(20, v) = Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
    shadowed.At(21, v) = Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
  }
  EXPECT_TRUE(CutOf(shadowed.cloud, shadowed.view).occluded);
  // A surface 1 cm nearer is the same object's next face, within the sensor's noise.
  CutScene step;
  step.Beside(20, 26, 0.99f);
  EXPECT_FALSE(CutOf(step.cloud, step.view).cut());
  // Something farther beside it (the wall behind) hides nothing.
  CutScene behind;
  behind.Beside(20, 26, 1.6f);
  EXPECT_FALSE(CutOf(behind.cloud, behind.view).cut());
  // A single nearer pixel (a speck of noise) is not an occluder.
  CutScene speck;
  speck.At(20, 12).z() = 0.8f;
  EXPECT_FALSE(CutOf(speck.cloud, speck.view).cut());
}

// The box reaches down to the support, so only a cut top shortens its
// height: a nearer thing beside or below the view hides its sides or its
// foot, one bordering its highest points (or the image edge there) its top.
TEST(CutOf, OnlyACutAtItsHighestPointsCutsItsTop) {
  const Eigen::Vector3f up(0, -1, 0);  // upwards is up the image
  CutScene side;
  side.Beside(20, 26, 0.8f);
  EXPECT_TRUE(CutOf(side.cloud, side.view, up).occluded);
  EXPECT_FALSE(CutOf(side.cloud, side.view, up).top_cut);
  EXPECT_TRUE(CutOf(side.cloud, side.view).top_cut) << "without up any cut may be the top";
  CutScene below;
  below.Rows(18, 23, 0.8f);
  EXPECT_TRUE(CutOf(below.cloud, below.view, up).occluded);
  EXPECT_FALSE(CutOf(below.cloud, below.view, up).top_cut);
  CutScene above;
  above.Rows(4, 8, 0.8f);
  EXPECT_TRUE(CutOf(above.cloud, above.view, up).top_cut);
  std::vector<int> at_top, at_bottom;
  for (int u = 10; u < 20; ++u) {
    for (int v = 0; v < 6; ++v) at_top.push_back(v * 40 + u);
    for (int v = 24; v < 30; ++v) at_bottom.push_back(v * 40 + u);
  }
  CutScene scene;
  EXPECT_TRUE(CutOf(scene.cloud, at_top, up).top_cut);
  EXPECT_TRUE(CutOf(scene.cloud, at_bottom, up).truncated);
  EXPECT_FALSE(CutOf(scene.cloud, at_bottom, up).top_cut);
}

// A segmentation can split one object in two without anything in front
// (grabber_sequences: a 0.25 m piece, then the whole 0.31 m object, which
// the height gate then called another object). A view whose top borders
// another view at its depth that rises higher may be its lower piece.
TEST(CutOf, AViewWhoseTopBordersAHigherViewAtItsDepthHasItsTopCut) {
  const Eigen::Vector3f up(0, -1, 0);  // upwards is up the image
  // The scene's own view (0) and `other` (1).
  const auto views = [&](const CutScene& scene, const std::vector<int>& other) {
    return MapViews(scene.cloud, {&scene.view, &other}, {up, up});
  };
  const auto block = [](int u0, int u1, int v0, int v1) {
    std::vector<int> out;
    for (int v = v0; v < v1; ++v) {
      for (int u = u0; u < u1; ++u) out.push_back(v * 40 + u);
    }
    return out;
  };
  CutScene scene;
  scene.Rows(3, 8, 1.0f);  // the object goes on above the view, at its depth
  const std::vector<int> piece = block(10, 20, 3, 8);
  const ViewMap map = views(scene, piece);
  const ViewCut lower = CutOf(scene.cloud, scene.view, up, {}, map.Of(0));
  EXPECT_TRUE(lower.top_cut);
  EXPECT_FALSE(lower.cut()) << "nothing hides its sides: its width holds";
  EXPECT_FALSE(CutOf(scene.cloud, scene.view, up).top_cut) << "without the other views nothing tells";
  // The higher piece's top borders nothing higher.
  EXPECT_FALSE(CutOf(scene.cloud, piece, up, {}, map.Of(1)).top_cut);
  // Two objects of one height side by side at one depth keep their tops.
  CutScene pair;
  pair.Beside(20, 30, 1.0f);
  EXPECT_FALSE(CutOf(pair.cloud, pair.view, up, {}, views(pair, block(20, 30, 8, 18)).Of(0)).top_cut);
  // Nor is the view's top cut by a higher view farther behind it.
  CutScene behind;
  behind.Rows(3, 8, 1.5f);
  EXPECT_FALSE(CutOf(behind.cloud, behind.view, up, {}, views(behind, piece).Of(0)).top_cut);
}

TEST(CutOf, AViewOnTheImagesOuterPixelsIsTruncatedAndAnUnorganizedCloudSaysNothing) {
  CutScene scene;
  std::vector<int> at_border;
  for (int v = 8; v < 18; ++v) {
    for (int u = 0; u < 6; ++u) at_border.push_back(v * 40 + u);
  }
  EXPECT_TRUE(CutOf(scene.cloud, at_border).truncated);
  EXPECT_FALSE(CutOf(scene.cloud, at_border).occluded);
  PointCloud unorganized(100, 1);
  for (auto& p : unorganized.positions()) p = Eigen::Vector3f(0, 0, 1);
  EXPECT_FALSE(CutOf(unorganized, {0, 1, 2}).cut());
  EXPECT_FALSE(CutOf(scene.cloud, {}).cut());
}

Observation Mug(const Eigen::Vector3d& at) {
  Observation o;
  o.position = at;
  o.extent = Eigen::Vector3d(0.09, 0.08, 0.11);
  o.color_histogram.assign(12, 0.0f);
  o.color_histogram[3] = 0.8f;
  o.color_histogram[4] = 0.2f;
  o.shape = ShapeName::kCylinder;
  o.shape_confidence = 0.9f;
  return o;
}

// A mug of the same shape and size, its colour mostly in another hue bin:
// within appearance_gate of a mug, beyond look_alike_gate.
Observation MugOfAnotherColour(const Eigen::Vector3d& at) {
  Observation o = Mug(at);
  o.color_histogram.assign(12, 0.0f);
  o.color_histogram[3] = 0.2f;
  o.color_histogram[9] = 0.8f;
  return o;
}

ObjectBelief Remembered(const std::string& id, const Observation& o) {
  ObjectBelief b;
  b.identity = id;
  Observe(b, o, 1000, 0, "f0");
  return b;
}

TEST(Resolve, AnObjectInPlaceKeepsItsIdentityAndAStrangerIsNew) {
  const std::vector<ObjectBelief> beliefs = {Remembered("a", Mug({0, 0, 0.8}))};
  Observation box = Mug({0.02, 0, 0.8});
  box.shape = ShapeName::kBox;
  box.color_histogram.assign(12, 0.0f);
  box.color_histogram[9] = 1.0f;
  const Resolution r = Resolve({Mug({0.01, 0.01, 0.8}), box}, beliefs, {PlaceView::kUnknown}, ResolverParams{});
  EXPECT_EQ(r.belief_of, (std::vector<int>{0, -1}));
  EXPECT_GT(r.probability[0], 0.9);
  EXPECT_EQ(r.probability[1], 1.0);  // nothing it could have been
}

TEST(Resolve, AMovedObjectWithoutALookAlikeKeepsItsIdentityOnceItWasSeenToLeave) {
  const std::vector<ObjectBelief> beliefs = {Remembered("a", Mug({0, 0, 0.8}))};
  const Observation moved = Mug({0.6, 0.1, 0.8});
  EXPECT_EQ(Resolve({moved}, beliefs, {PlaceView::kEmpty}, ResolverParams{}).belief_of, (std::vector<int>{0}));
  // Its place out of view: by default a resembling new object is as likely,
  // so it is new, and says it may be a.
  const Resolution unseen = Resolve({moved}, beliefs, {PlaceView::kUnknown}, ResolverParams{});
  EXPECT_EQ(unseen.belief_of, (std::vector<int>{-1}));
  ASSERT_EQ(unseen.candidates[0].size(), 1u);
  EXPECT_EQ(unseen.candidates[0][0].belief, 0);
  // Trusting a close look (unseen_move_appearance_gate), it is a.
  ResolverParams trusting;
  trusting.unseen_move_appearance_gate = 0.1;
  EXPECT_EQ(Resolve({moved}, beliefs, {PlaceView::kUnknown}, trusting).belief_of, (std::vector<int>{0}));
  // Its place seen taken: it may still stand there, hidden; this is another one.
  EXPECT_EQ(Resolve({moved}, beliefs, {PlaceView::kOccupied}, trusting).belief_of, (std::vector<int>{-1}));
  // Gone earlier and back somewhere else: the same object.
  std::vector<ObjectBelief> gone = beliefs;
  gone[0].state = ObjectState::kGone;
  EXPECT_EQ(Resolve({moved}, gone, {PlaceView::kUnknown}, ResolverParams{}).belief_of, (std::vector<int>{0}));
  // Two look-alikes of it seen at once, both away: neither is assumed to be it.
  EXPECT_EQ(Resolve({moved, Mug({-0.6, 0.1, 0.8})}, gone, {PlaceView::kUnknown}, ResolverParams{}).belief_of,
            (std::vector<int>{-1, -1}));
  // A sensor-frame view (no camera pose) is never one of the world-frame beliefs.
  Observation unposed = Mug({0, 0, 0.8});
  unposed.frame = PositionFrame::kSensor;
  EXPECT_EQ(Resolve({unposed}, beliefs, {PlaceView::kEmpty}, ResolverParams{}).belief_of, (std::vector<int>{-1}));
}

TEST(Resolve, LookAlikesAwayFromTheirPlacesAreNotMergedButNamedAsCandidates) {
  const std::vector<ObjectBelief> beliefs = {Remembered("a", Mug({0, 0, 0.8})), Remembered("b", Mug({1.2, 0, 0.8}))};
  const std::vector<PlaceView> unseen = {PlaceView::kUnknown, PlaceView::kUnknown};
  // Both seen: each keeps its own identity, never both the same one.
  EXPECT_EQ(Resolve({Mug({1.19, 0.01, 0.8}), Mug({0.01, 0, 0.8})}, beliefs, unseen, ResolverParams{}).belief_of,
            (std::vector<int>{1, 0}));
  // One of the pair seen away from both places: a new object, and the
  // result says which two it may be instead, a nearly even split.
  const Resolution r = Resolve({Mug({0.6, 0.5, 0.8})}, beliefs, unseen, ResolverParams{});
  EXPECT_EQ(r.belief_of, (std::vector<int>{-1}));
  ASSERT_EQ(r.candidates[0].size(), 2u);
  std::set<int> named = {r.candidates[0][0].belief, r.candidates[0][1].belief};
  EXPECT_EQ(named, (std::set<int>{0, 1}));
  EXPECT_NEAR(r.candidates[0][0].probability, r.candidates[0][1].probability, 0.1);
  EXPECT_LT(r.candidates[0][0].probability + r.candidates[0][1].probability, 1.0);
  // a's place seen empty: it is a, moved.
  EXPECT_EQ(Resolve({Mug({0.6, 0.5, 0.8})}, beliefs, {PlaceView::kEmpty, PlaceView::kUnknown}, ResolverParams{}).belief_of,
            (std::vector<int>{0}));
}

TEST(Resolve, TheAssignmentIsGlobal) {
  // o0 is nearest a, but o1 can only be a: the frame's best is o0 → b, o1 → a.
  ObjectBelief a = Remembered("a", Mug({0, 0, 0.8}));
  ObjectBelief b = Remembered("b", Mug({0.15, 0, 0.8}));
  const Resolution r = Resolve({Mug({0.06, 0, 0.8}), Mug({-0.12, 0, 0.8})}, {a, b},
                               {PlaceView::kUnknown, PlaceView::kUnknown}, ResolverParams{});
  EXPECT_EQ(r.belief_of, (std::vector<int>{1, 0}));
}

Observation Carton(const Eigen::Vector3d& at) {
  Observation o = Mug(at);
  o.extent = Eigen::Vector3d(0.20, 0.15, 0.12);
  o.shape = ShapeName::kBox;
  return o;
}

TEST(Resolve, AnObjectPushedAsideByLessThanItsSizeIsItselfNotALookAlikeThatLeftEarlier) {
  // a stood at the origin; its look-alike b was taken away earlier.
  ObjectBelief a = Remembered("a", Carton({0, 0, 0.8}));
  ObjectBelief b = Remembered("b", Carton({0.7, 0.3, 0.8}));
  b.state = ObjectState::kGone;
  // a's place is in view and occupied, yet the only carton there stands
  // 15 cm off: beyond the place gate, its box overlapping a's.
  const Observation pushed = Carton({0.15, 0.02, 0.8});
  const Resolution r = Resolve({pushed}, {a, b}, {PlaceView::kOccupied, PlaceView::kUnknown}, ResolverParams{});
  EXPECT_EQ(r.belief_of, (std::vector<int>{0}));
  // Its place out of view, nothing says a is missing from it: the view is
  // b come back (gone, and the only look-alike seen to leave).
  EXPECT_EQ(Resolve({pushed}, {a, b}, {PlaceView::kUnknown, PlaceView::kUnknown}, ResolverParams{}).belief_of,
            (std::vector<int>{1}));
  // Further than the boxes' reach it is no push.
  EXPECT_EQ(Resolve({Carton({0.35, 0, 0.8})}, {a, b}, {PlaceView::kOccupied, PlaceView::kUnknown}, ResolverParams{}).belief_of,
            (std::vector<int>{1}));
}

TEST(Resolve, APieceBesideAnObjectInItsPlaceIsNotALookAlikeThatMovedThere) {
  ObjectBelief a = Remembered("a", Carton({0, 0, 0.8}));
  ObjectBelief b = Remembered("b", Carton({0.8, 0.3, 0.8}));
  b.state = ObjectState::kGone;  // seen to leave: a carton elsewhere may be b
  // a seen in its place, over-segmented: a sliver of its side is cut off
  // by the image border, so its box only bounds a's from below and looks
  // like a carton.
  Observation sliver = Carton({0.05, 0.06, 0.8});
  sliver.extent = Eigen::Vector3d(0.20, 0.03, 0.12);
  sliver.truncated = true;
  ASSERT_LE(AppearanceDistance(sliver, b, ResolverParams{}), ResolverParams{}.moved_appearance_gate);
  const Resolution r = Resolve({Carton({0, -0.01, 0.8}), sliver}, {a, b}, {PlaceView::kOccupied, PlaceView::kUnknown},
                               ResolverParams{});
  EXPECT_EQ(r.belief_of, (std::vector<int>{0, -1}));
  EXPECT_EQ(PiecesBesideTheirObjects({Carton({0, -0.01, 0.8}), sliver}, {a, b}, ResolverParams{},
                                     AppearanceMatrix({Carton({0, -0.01, 0.8}), sliver}, {a, b}, ResolverParams{})),
            (std::vector<int>{-1, 0}));
  // A whole carton beside it is no piece: b, back.
  EXPECT_EQ(Resolve({Carton({0, -0.01, 0.8}), Carton({0.05, 0.25, 0.8})}, {a, b},
                    {PlaceView::kOccupied, PlaceView::kUnknown}, ResolverParams{})
                .belief_of,
            (std::vector<int>{0, 1}));
}

// Two look-alike cartons 15 cm apart; the first is seen in its place and
// over-segmented, the second not seen. The smaller piece's box is nearly
// the whole carton's (a side and an edge of the top), so it is no sliver
// by volume, and it lies within the second carton's place gate. It stands
// 2 cm from the first carton's place: a piece of it, not the second
// carton (seed 805 of the identity benchmark: the piece took the other's
// identity, moved that belief onto the first carton, and the two traded
// identities for eight frames).
TEST(Resolve, APieceOfAnObjectIsNotAFartherLookAlikeWithinWhosePlaceGateItLies) {
  const ObjectBelief a = Remembered("a", Carton({0, 0, 0.8}));
  const ObjectBelief b = Remembered("b", Carton({0.15, 0, 0.8}));
  Observation whole = Carton({-0.01, 0, 0.8});
  whole.points = 3456;
  Observation piece = Carton({0.02, 0, 0.8});
  piece.extent = 0.85 * a.extent;
  piece.points = 484;
  for (Observation* o : {&whole, &piece}) o->position_uncertainty = 0.03;
  const ResolverParams params;
  ASSERT_TRUE(WithinPlaceGate(piece, b, params));
  ASSERT_GE(piece.extent.prod(), 0.5 * a.extent.prod());
  const Resolution r = Resolve({whole, piece}, {a, b}, {PlaceView::kOccupied, PlaceView::kUnknown}, params);
  EXPECT_EQ(r.belief_of, (std::vector<int>{0, -1}));
  // The second carton seen whole in its own place is itself; and a view
  // with as many points as the first carton's is no piece of it: the
  // second carton, nudged towards the first.
  Observation second = Carton({0.15, 0.005, 0.8});
  second.points = 3000;
  EXPECT_EQ(Resolve({whole, second}, {a, b}, {PlaceView::kOccupied, PlaceView::kOccupied}, params).belief_of,
            (std::vector<int>{0, 1}));
  Observation nudged = piece;
  nudged.points = 3000;
  EXPECT_EQ(Resolve({whole, nudged}, {a, b}, {PlaceView::kOccupied, PlaceView::kUnknown}, params).belief_of,
            (std::vector<int>{0, 1}));
}

TEST(Resolve, AnObjectSeenInTwoLargePiecesInItsPlaceIsNotAlsoALookAlikeThatLeftEarlier) {
  ObjectBelief a = Remembered("a", Carton({0, 0, 0.8}));
  ObjectBelief b = Remembered("b", Carton({0.6, 0.3, 0.8}));
  b.state = ObjectState::kGone;  // seen to leave: a carton elsewhere may be b
  // a, in its place, falls into a thin piece on its place and a larger one
  // a few centimetres off: more than half of a, so no sliver, and within a's
  // place gate, so standing where a stands.
  Observation thin = Carton({-0.01, -0.01, 0.8});
  thin.extent = Eigen::Vector3d(0.18, 0.12, 0.12);
  Observation large = Carton({0.035, 0.03, 0.8});
  large.extent = Eigen::Vector3d(0.24, 0.12, 0.12);
  const ResolverParams params;
  ASSERT_LE(AppearanceDistance(large, b, params), params.moved_appearance_gate);
  ASSERT_GE(large.extent.prod(), 0.5 * a.extent.prod());
  const Resolution r = Resolve({thin, large}, {a, b}, {PlaceView::kOccupied, PlaceView::kUnknown}, params);
  EXPECT_EQ(std::count(r.belief_of.begin(), r.belief_of.end(), 0), 1);
  EXPECT_EQ(std::count(r.belief_of.begin(), r.belief_of.end(), 1), 0) << "a piece of a took b's identity";
  // Away from a's place the same carton is b, back.
  Observation elsewhere = large;
  elsewhere.position = Eigen::Vector3d(0.3, -0.3, 0.8);
  EXPECT_EQ(Resolve({thin, elsewhere}, {a, b}, {PlaceView::kOccupied, PlaceView::kUnknown}, params).belief_of,
            (std::vector<int>{0, 1}));
}

// Occlusion and the image border only shorten a view. A mug whose top was
// seen three times is 11 cm tall; a view of the same colour and shape a
// fifth taller, in its place, is another object (seed 504 of the identity
// benchmark without poses: a taller object put back beside an unseen one's
// place took its identity). One view may be a low piece of an
// over-segmented object, so a belief seen once says nothing of its height.
TEST(Resolve, AViewTallerThanAnObjectWhoseTopWasSeenIsAnotherObject) {
  ObjectBelief a = Remembered("a", Mug({0, 0, 0.8}));
  const ObjectBelief seen_once = a;
  for (int f = 1; f < 3; ++f) Observe(a, Mug({0, 0, 0.8}), 1000 + f, f, "f");
  Observation taller = Mug({0.01, 0, 0.8});
  taller.extent.z() = 1.2 * a.extent.z();
  const ResolverParams params;
  ASSERT_LT(AppearanceDistance(taller, a, params), 0.05) << "alike but for the height";
  EXPECT_EQ(Resolve({taller}, {a}, {PlaceView::kOccupied}, params).belief_of, (std::vector<int>{-1}));
  EXPECT_EQ(Resolve({taller}, {seen_once}, {PlaceView::kOccupied}, params).belief_of, (std::vector<int>{0}));
  Observation a_little_taller = taller;
  a_little_taller.extent.z() = 1.1 * a.extent.z();
  EXPECT_EQ(Resolve({a_little_taller}, {a}, {PlaceView::kOccupied}, params).belief_of, (std::vector<int>{0}));
  Observation shorter = taller;
  shorter.extent.z() = 0.7 * a.extent.z();  // hidden behind something lower
  EXPECT_EQ(Resolve({shorter}, {a}, {PlaceView::kOccupied}, params).belief_of, (std::vector<int>{0}));
  ResolverParams off;
  off.height_gate = 0;
  EXPECT_EQ(Resolve({taller}, {a}, {PlaceView::kOccupied}, off).belief_of, (std::vector<int>{0}));
}

// A piece of an over-segmented object beside the view matched to it
// carries its identity. It may rise above that view when the view's top
// is cut by it (the object goes on into the piece); beside a whole view,
// a piece taller than the object is something else.
TEST(IsFragmentOf, APieceBesideAViewWhoseTopIsCutMayRiseAboveIt) {
  Observation whole = Mug({0, 0, 0.8});
  const ObjectBelief b = Remembered("a", whole);
  Observation piece = Mug({0.03, 0, 0.8});
  piece.extent = Eigen::Vector3d(0.05, 0.04, 1.3 * whole.extent.z());
  EXPECT_FALSE(IsFragmentOf(piece, whole, b));
  whole.top_cut = true;
  EXPECT_TRUE(IsFragmentOf(piece, whole, b));
  piece.extent.x() = b.extent.maxCoeff() + 0.05;  // wider than the object: never a piece of it
  EXPECT_FALSE(IsFragmentOf(piece, whole, b));
  piece.extent.x() = 0.05;
  piece.position.x() = 0.4;  // away from the object
  EXPECT_FALSE(IsFragmentOf(piece, whole, b));
}

// A carton seen only at the image border, five times, its top cut off
// (13 of its 16 cm), says nothing of its height: its first view with the
// top is the carton (seed 1102 of the identity benchmark: the carton moved
// while its place was out of view, was seen cut for six frames, and its
// first full-height view became a third identity). Its height is the
// tallest view's from then on, and later cut views do not lower it.
TEST(Resolve, AnObjectWhoseTopWasNeverSeenHasNoHeightToHoldTo) {
  const auto carton = [](double height, bool top_cut) {
    Observation o;
    o.position = Eigen::Vector3d(0, 0, 0.8);
    o.extent = Eigen::Vector3d(0.165, 0.075, height);
    o.color_histogram.assign(12, 0.0f);
    o.color_histogram[6] = 1.0f;
    o.shape = ShapeName::kBox;
    o.shape_confidence = 0.9f;
    o.truncated = top_cut;
    o.top_cut = top_cut;
    return o;
  };
  ObjectBelief b;
  b.identity = "carton";
  for (int f = 0; f < 5; ++f) Observe(b, carton(0.134, true), 1000 + f, f, "f");
  EXPECT_EQ(b.tops_seen, 0);
  const ResolverParams params;
  const Observation whole = carton(0.158, false);
  ASSERT_GT(whole.extent.z(), (1 + params.height_gate) * b.extent.z());
  EXPECT_EQ(Resolve({whole}, {b}, {PlaceView::kOccupied}, params).belief_of, (std::vector<int>{0}));
  Observe(b, whole, 2000, 5, "f");
  Observe(b, whole, 2001, 6, "f");
  EXPECT_EQ(b.tops_seen, 2);
  EXPECT_DOUBLE_EQ(b.extent.z(), 0.158);
  Observation low = carton(0.05, false);  // a low piece of it, over-segmented
  Observe(b, low, 2002, 7, "f");
  EXPECT_DOUBLE_EQ(b.extent.z(), 0.158);
  EXPECT_EQ(b.tops_seen, 3);
  // Now it has a height: a view a fifth taller is another object.
  EXPECT_EQ(Resolve({carton(0.19, false)}, {b}, {PlaceView::kOccupied}, params).belief_of, (std::vector<int>{-1}));
  ResolverParams off;
  off.height_gate = 0;
  EXPECT_EQ(Resolve({carton(0.19, false)}, {b}, {PlaceView::kOccupied}, off).belief_of, (std::vector<int>{0}));
}

// A mug was last seen at the origin; since then a mug just like it turned
// up 60 cm away (first seen later, three times). In the first mug's place
// stands something of another colour: alike enough for a view of the mug
// itself (within appearance_gate) but not even a look-alike of it. It is
// something new put there, and the first mug is no longer there: the mug
// seen since may be it (seed 801 of the identity benchmark: a carton moved
// while its place was out of view, and another object put there took its
// identity).
TEST(Resolve, AViewUnlikeAnObjectWhoseLookAlikeTurnedUpSinceIsSomethingElseInItsPlace) {
  const ObjectBelief a = Remembered("a", Mug({0, 0, 0.8}));
  ObjectBelief since;
  since.identity = "since";
  for (int f = 0; f < 3; ++f) Observe(since, Mug({0.6, 0, 0.8}), 2000 + f, 1 + f, "f");
  const Observation other = MugOfAnotherColour({0.01, 0.01, 0.8});
  const ResolverParams params;
  const double distance = AppearanceDistance(other, a, params);
  ASSERT_GT(distance, params.look_alike_gate);
  ASSERT_LE(distance, params.appearance_gate);
  const std::vector<PlaceView> places = {PlaceView::kOccupied, PlaceView::kUnknown};
  EXPECT_EQ(Successors({a, since}, params), (std::vector<int>{1, -1}));
  const Resolution r = Resolve({other}, {a, since}, places, params);
  EXPECT_EQ(r.belief_of, (std::vector<int>{-1}));
  EXPECT_EQ(r.displaced, (std::vector<bool>{true, false}));
  // Without the mug seen since, nothing says the first one left: the view
  // is the first mug, seen badly.
  const Resolution alone = Resolve({other}, {a}, {PlaceView::kOccupied}, params);
  EXPECT_EQ(alone.belief_of, (std::vector<int>{0}));
  // A mug in its place may be either: it stays the first one, with the
  // doubt said (seed 1102: a carton's look-alike put where the carton had
  // stood before anyone saw it leave took its identity at 0.99). Both
  // views fit the first mug alike, so it is as likely new; without the mug
  // seen since, nothing says it may be.
  const Resolution in_place = Resolve({Mug({0.01, 0.01, 0.8})}, {a, since}, places, params);
  EXPECT_EQ(in_place.belief_of, (std::vector<int>{0}));
  EXPECT_NEAR(in_place.probability[0], 0.5, 0.05);
  ASSERT_EQ(in_place.candidates[0].size(), 1u);
  EXPECT_EQ(in_place.candidates[0][0].belief, 0);
  const Resolution unrivalled = Resolve({Mug({0.01, 0.01, 0.8})}, {a}, {PlaceView::kOccupied}, params);
  EXPECT_GT(unrivalled.probability[0], 0.95);
  EXPECT_TRUE(unrivalled.candidates[0].empty());
  // One that fits the first mug closer than the mug seen since does is
  // likelier the first.
  ObjectBelief unlike = since;
  unlike.color_histogram[3] = 0.6f, unlike.color_histogram[4] = 0.1f, unlike.color_histogram[5] = 0.3f;
  ASSERT_LE(AppearanceDistance(ViewOf(unlike), a, params), params.moved_appearance_gate);
  const Resolution closer = Resolve({Mug({0.01, 0.01, 0.8})}, {a, unlike}, places, params);
  EXPECT_GT(closer.probability[0], 0.75);
  EXPECT_LT(closer.probability[0], 0.95);
  // Something else beside the place (its footprint clear of the mug's) does
  // not say the mug left.
  Observation beside = other;
  beside.position = Eigen::Vector3d(0.1, 0, 0.8);
  const Resolution r_beside = Resolve({beside}, {a, since}, places, params);
  EXPECT_EQ(r_beside.displaced, (std::vector<bool>{false, false}));
}

// A camera looking along +z at a wall 2 m away; `object_mm` puts a box's
// front at that depth in the pixels of [u0, u1) × [v0, v1).
// Six objects on a table, seen by a camera that turns and moves between
// frames; one object was moved. The registration puts the camera back.
TEST(EstimateSensorPose, RecoversTheCameraMotionFromStaticObjectsDespiteAMovedOne) {
  // Beliefs' frame: the first camera's optical frame, y down.
  const Eigen::Vector3d up(0, -1, 0);
  const std::vector<Eigen::Vector3d> table = {{-0.4, 0.3, 1.2}, {0.1, 0.32, 1.0}, {0.35, 0.28, 1.4},
                                              {-0.1, 0.3, 1.6}, {0.5, 0.31, 1.1}, {-0.3, 0.29, 0.9}};
  Eigen::Isometry3d truth = Eigen::Isometry3d::Identity();
  truth.linear() = Eigen::AngleAxisd(8 * std::numbers::pi / 180, up).toRotationMatrix();
  truth.translation() = Eigen::Vector3d(0.12, 0.01, -0.05);
  std::vector<MotionLandmark> landmarks;
  for (std::size_t i = 0; i < table.size(); ++i) {
    MotionLandmark l;
    l.seen = truth.inverse() * table[i];
    if (i == 2) l.seen += Eigen::Vector3d(0.3, 0, 0.2);  // moved since
    l.remembered = table;  // all look alike: only the layout tells
    landmarks.push_back(l);
  }
  const Eigen::Vector3d up_sensor = truth.linear().inverse() * up;
  const MotionEstimate e = EstimateSensorPose(landmarks, up_sensor, up, Eigen::Isometry3d::Identity());
  ASSERT_TRUE(e.ok);
  EXPECT_EQ(e.inliers, 5);
  EXPECT_LT((e.sensor_to_beliefs.translation() - truth.translation()).norm(), 0.005);
  EXPECT_LT(Eigen::AngleAxisd(e.sensor_to_beliefs.linear().transpose() * truth.linear()).angle(), 0.2 * std::numbers::pi / 180);
  // One object cannot fix a turn: no estimate.
  EXPECT_FALSE(EstimateSensorPose({landmarks[0]}, up_sensor, up, Eigen::Isometry3d::Identity()).ok);
}

// Observations of a few look-alike mugs as a camera at `camera_to_world`
// sees them (sensor frame, boxes' z axis along the table's normal).
std::vector<Observation> SeenFrom(const Eigen::Isometry3d& camera_to_world, const std::vector<Eigen::Vector3d>& world) {
  std::vector<Observation> out;
  const Eigen::Isometry3d to_camera = camera_to_world.inverse();
  const Eigen::Quaterniond up_in_camera(to_camera.linear());
  for (const auto& p : world) {
    Observation o = Mug(to_camera * p);
    o.orientation = Eigen::Vector4d(up_in_camera.x(), up_in_camera.y(), up_in_camera.z(), up_in_camera.w());
    out.push_back(o);
  }
  return out;
}

Eigen::Isometry3d Orbit(double yaw, double look_aside = 0) {
  // 1.3 m from the table's centre, 0.6 m above it, looking at it or
  // `look_aside` metres beside it; z up.
  const Eigen::Vector3d eye(1.3 * std::cos(yaw), 1.3 * std::sin(yaw), 1.35);
  const Eigen::Vector3d aside(-std::sin(yaw), std::cos(yaw), 0);
  const Eigen::Vector3d forward = (Eigen::Vector3d(0, 0, 0.75) + look_aside * aside - eye).normalized();
  const Eigen::Vector3d right = forward.cross(Eigen::Vector3d::UnitZ()).normalized();
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() << right, forward.cross(right), forward;
  pose.translation() = eye;
  return pose;
}

const std::vector<Eigen::Vector3d> kMugs = {{0, 0, 0.8}, {0.3, 0.1, 0.8}, {-0.25, 0.2, 0.8}, {0.1, -0.3, 0.8}};

TEST(IdentityTracker, WithoutCameraPosesTheMotionIsEstimatedAndLookAlikesKeepTheirIdentities) {
  for (const bool estimate : {true, false}) {
    ResolverParams params;
    params.estimate_motion = estimate;
    IdentityTracker tracker(params);
    std::vector<std::string> first;
    int kept = 0, estimated = 0, warnings = 0;
    for (int f = 0; f < 10; ++f) {
      TrackerFrame frame;
      // 8 degrees round the table a frame, looking 8 cm to either side in
      // turn: a turn of up to 15 degrees a frame.
      frame.observations = SeenFrom(Orbit(0.14 * f, f % 2 ? 0.08 : -0.08), kMugs);
      const TrackResult r = tracker.Track(frame);
      estimated += r.motion_estimated;
      warnings += static_cast<int>(r.warnings.size());
      for (std::size_t i = 0; i < kMugs.size(); ++i) {
        if (f == 0) first.push_back(r.observations[i].identity);
        kept += r.observations[i].identity == first[i];
      }
    }
    if (estimate) {
      EXPECT_EQ(kept, 40);
      EXPECT_EQ(estimated, 9);
      EXPECT_EQ(warnings, 0);
      EXPECT_EQ(tracker.beliefs().size(), 4u);
    } else {
      // In the sensor frame every turn looks like the mugs moving, and
      // warned of once.
      EXPECT_LT(kept, 20);
      EXPECT_EQ(warnings, 1);
    }
  }
}

TEST(IdentityTracker, WhenTheMotionCannotBeEstimatedItSaysSoAndMergesNothing) {
  IdentityTracker tracker(ResolverParams{});
  TrackerFrame frame;
  frame.observations = SeenFrom(Orbit(0), kMugs);
  tracker.Track(frame);
  // The camera jumped half way round, and shows a single mug: nothing
  // agrees on a motion, and a look-alike is not taken for any of the four.
  frame.observations = SeenFrom(Orbit(2.5), {kMugs[1]});
  const TrackResult r = tracker.Track(frame);
  EXPECT_FALSE(r.motion_estimated);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("could not be estimated"), std::string::npos) << r.warnings[0];
  EXPECT_TRUE(r.observations[0].is_new);
}

// An object first seen over-segmented (its handle a hypothesis of its own,
// listed first) is one new identity, minted from its larger piece; the
// piece is its fragment. A mug beside it, as large as the handle, is not.
TEST(IdentityTracker, ANewObjectSeenInPiecesIsOneIdentity) {
  IdentityTracker tracker(ResolverParams{});
  TrackerFrame frame;
  frame.camera_to_world = Eigen::Isometry3d::Identity();
  Observation handle = Mug({0.06, 0, 0.8});
  handle.extent = Eigen::Vector3d(0.04, 0.015, 0.07);
  Observation stranger = Mug({0.4, 0, 0.8});
  stranger.extent = handle.extent;
  stranger.color_histogram.assign(12, 0.0f);
  stranger.color_histogram[9] = 1.0f;
  frame.observations = {handle, Mug({0, 0, 0.8}), stranger};
  const TrackResult r = tracker.Track(frame);
  ASSERT_EQ(r.observations.size(), 3u);
  EXPECT_TRUE(r.observations[1].is_new);
  EXPECT_TRUE(r.observations[0].fragment);
  EXPECT_EQ(r.observations[0].identity, r.observations[1].identity);
  EXPECT_TRUE(r.observations[2].is_new);
  EXPECT_NE(r.observations[2].identity, r.observations[1].identity);
  EXPECT_EQ(tracker.beliefs().size(), 2u);
}

TEST(IdentityTracker, TwoNewLookAlikesSideBySideAreTwoIdentities) {
  IdentityTracker tracker(ResolverParams{});
  TrackerFrame frame;
  frame.camera_to_world = Eigen::Isometry3d::Identity();
  Observation left = Mug({0, 0, 0.8});
  Observation right = Mug({0.092, 0, 0.8});  // touching: within a mug's reach of the other's centre
  right.extent = Eigen::Vector3d(0.088, 0.078, 0.11);
  frame.observations = {right, left};
  const TrackResult r = tracker.Track(frame);
  ASSERT_EQ(r.observations.size(), 2u);
  EXPECT_TRUE(r.observations[0].is_new);
  EXPECT_TRUE(r.observations[1].is_new);
  EXPECT_FALSE(r.observations[0].fragment);
  EXPECT_NE(r.observations[0].identity, r.observations[1].identity);
  EXPECT_EQ(tracker.beliefs().size(), 2u);
}

// Without poses the doubt about where the estimated pose puts an object is
// the registration's residual, never less than the declared pose noise:
// four mugs agreeing exactly leave the place gate of an unseen fifth mug
// at 0.12 m + 3 (5 mm + 0.3° at its range), about 16 cm. A look-alike
// 10 cm from its place is the fifth mug nudged; one 16.5 cm away is a new
// mug (a fixed floor of a third of the 5 cm inlier distance made that gate
// 17 cm, and a look-alike put back 18 cm from an unseen object took its
// identity in the benchmark).
TEST(IdentityTracker, WithoutPosesThePlaceGateGrowsByTheRegistrationsResidual) {
  const Eigen::Vector3d fifth(-0.3, -0.25, 0.8);
  for (const double offset : {0.10, 0.165}) {
    SCOPED_TRACE(offset);
    IdentityTracker tracker(ResolverParams{});
    std::vector<Eigen::Vector3d> world = kMugs;
    world.push_back(fifth);
    TrackerFrame frame;
    frame.observations = SeenFrom(Orbit(0), world);
    const TrackResult first = tracker.Track(frame);
    world.back() = fifth + Eigen::Vector3d(offset, 0, 0);
    frame.observations = SeenFrom(Orbit(0.1), world);
    frame.frame_index = 1;
    const TrackResult second = tracker.Track(frame);
    ASSERT_TRUE(second.motion_estimated);
    EXPECT_EQ(second.motion_inliers, 4);
    for (std::size_t i = 0; i < kMugs.size(); ++i) EXPECT_EQ(second.observations[i].identity, first.observations[i].identity);
    EXPECT_EQ(second.observations.back().identity == first.observations.back().identity, offset < 0.15);
  }
}

TEST(IdentityTracker, PlaceGatesGrowWithTheDeclaredPoseNoise) {
  // Look-alikes only position tells apart, seen through a pose 8 degrees
  // off (14-22 cm at their ranges): the declared noise decides.
  for (const double noise_deg : {0.0, 2.0}) {
    ResolverParams params;
    params.pose_noise_mm = 0;
    params.pose_noise_deg = noise_deg;
    IdentityTracker tracker(params);
    TrackerFrame frame;
    frame.camera_to_world = Orbit(0);
    frame.observations = SeenFrom(Orbit(0), kMugs);
    const TrackResult first = tracker.Track(frame);
    Eigen::Isometry3d reported = Orbit(0);
    reported.linear() = reported.linear() * Eigen::AngleAxisd(8 * std::numbers::pi / 180, Eigen::Vector3d::UnitY());
    frame.camera_to_world = reported;
    const TrackResult second = tracker.Track(frame);
    int kept = 0;
    for (std::size_t i = 0; i < kMugs.size(); ++i) kept += second.observations[i].identity == first.observations[i].identity;
    EXPECT_EQ(kept, noise_deg > 0 ? 4 : 0) << noise_deg;
    if (noise_deg == 0) {
      EXPECT_FALSE(second.observations[0].candidates.empty());
    }
  }
}

PointCloud WallScene(std::uint16_t object_mm, int u0, int u1, int v0, int v1, CameraIntrinsics* k_out) {
  const CameraIntrinsics k = synth::KinectIntrinsics(320, 240);
  Image depth(320, 240, PixelFormat::kMono16);
  for (int v = 0; v < 240; ++v) {
    for (int u = 0; u < 320; ++u) {
      depth.row<std::uint16_t>(v)[u] = (u >= u0 && u < u1 && v >= v0 && v < v1) ? object_mm : 2000;
    }
  }
  *k_out = k;
  return CloudFromDepth(depth, k);
}

// Frame f of a camera at the world origin (stamp 1000 + f ns), looking at
// `cloud` through `camera` when given (else the remembered places are not
// looked at).
TrackerFrame FrameAt(std::int64_t f, std::vector<Observation> seen, const PointCloud* cloud = nullptr,
                     const CameraIntrinsics& camera = {}) {
  TrackerFrame frame;
  frame.camera_to_world = Eigen::Isometry3d::Identity();
  frame.observations = std::move(seen);
  if (cloud) {
    frame.cloud = cloud;
    frame.camera = camera;
  }
  frame.stamp_ns = 1000 + f;
  frame.frame_index = f;
  return frame;
}

// A mug turns up 60 cm from where it stood while its old place was out of
// sight: nobody saw it leave, so it gets a new identity. Once its old
// place is seen empty, the new identity is folded into the old one. With
// a second mug unseen since, either may have come back: nothing is folded.
TEST(IdentityTracker, AnObjectThatCameBackWhereNobodyExpectedItIsFoldedIntoItsOldIdentity) {
  CameraIntrinsics k;
  const PointCloud wall = WallScene(2000, 0, 0, 0, 0, &k);  // sees through every place
  for (const bool second_mug : {false, true}) {
    IdentityTracker tracker(ResolverParams{});
    std::vector<Observation> first = {Mug({-0.3, 0, 1.5})};
    if (second_mug) first.push_back(Mug({0.3, 0.2, 1.5}));
    const std::string old = tracker.Track(FrameAt(0, first)).observations[0].identity;
    const Observation back = Mug({0.3, -0.2, 1.5});
    std::string young;
    for (int f = 1; f <= 3; ++f) {
      const TrackResult r = tracker.Track(FrameAt(f, {back}));
      EXPECT_TRUE(r.folded.empty());
      if (f == 1) young = r.observations[0].identity;
      EXPECT_EQ(r.observations[0].identity, young);
    }
    EXPECT_NE(young, old);
    const TrackResult r = tracker.Track(FrameAt(4, {back}, &wall, k));
    if (second_mug) {
      EXPECT_TRUE(r.folded.empty());
      EXPECT_EQ(r.observations[0].identity, young);
      EXPECT_EQ(tracker.beliefs().size(), 3u);
      continue;
    }
    ASSERT_EQ(r.folded.size(), 1u);
    EXPECT_EQ(r.folded[0], std::make_pair(young, old));
    EXPECT_EQ(r.observations[0].identity, old);
    ASSERT_EQ(tracker.beliefs().size(), 1u);
    const ObjectBelief& b = tracker.beliefs()[0];
    EXPECT_EQ(b.identity, old);
    EXPECT_EQ(b.sightings, 5);
    EXPECT_EQ(b.state, ObjectState::kPresent);
    EXPECT_EQ(b.first_seen_ns, 1000);
    EXPECT_EQ(b.last_seen_ns, 1004);
    EXPECT_NEAR((b.position - back.position).norm(), 0, 1e-9);
    EXPECT_EQ(r.changed, (std::vector<std::size_t>{0}));
    // From now on it is the old identity, in place.
    EXPECT_EQ(tracker.Track(FrameAt(5, {back}, &wall, k)).observations[0].identity, old);
  }
}

// A carton first seen in two large pieces side by side gets two
// identities (each piece could be a carton). Seen whole the next frame, it
// takes one of them, and its box covers where the other stood: two
// look-alikes cannot share a place, so the other is folded into it (seed
// 705 of the identity benchmark without poses: the second identity lived
// on beside the first, was later seen to leave, and a copy of the carton
// put on the table was folded into it). Two cartons that merely touch are
// left two.
TEST(IdentityTracker, TwoIdentitiesOfOneObjectInOnePlaceAreFoldedIntoTheOlder) {
  {
    IdentityTracker tracker(ResolverParams{});
    Observation left = Carton({-0.04, 0, 1.5}), right = Carton({0.04, 0, 1.5});
    left.extent = right.extent = Eigen::Vector3d(0.12, 0.11, 0.12);
    const TrackResult first = tracker.Track(FrameAt(0, {left, right}));
    ASSERT_EQ(tracker.beliefs().size(), 2u);
    ASSERT_NE(first.observations[0].identity, first.observations[1].identity);
    const TrackResult whole = tracker.Track(FrameAt(1, {Carton({0, 0, 1.5})}));
    ASSERT_EQ(whole.folded.size(), 1u);
    EXPECT_EQ(whole.observations[0].identity, whole.folded[0].second);
    EXPECT_NE(whole.folded[0].first, whole.folded[0].second);
    ASSERT_EQ(tracker.beliefs().size(), 1u);
    EXPECT_EQ(tracker.beliefs()[0].sightings, 3);
    EXPECT_EQ(tracker.beliefs()[0].state, ObjectState::kPresent);
    EXPECT_EQ(whole.changed, (std::vector<std::size_t>{0}));
  }
  IdentityTracker tracker(ResolverParams{});
  tracker.Track(FrameAt(0, {Carton({-0.1, 0, 1.5}), Carton({0.1, 0, 1.5})}));  // 20 cm long: touching
  const TrackResult one = tracker.Track(FrameAt(1, {Carton({-0.1, 0, 1.5})}));
  EXPECT_TRUE(one.folded.empty());
  EXPECT_EQ(tracker.beliefs().size(), 2u);
}

// A mug turns up 60 cm from where it stood while its old place was out of
// sight, and gets a new identity. Then the old place comes into view with
// something of another colour standing in it: that is a new object, the
// old mug is not there, and the new identity is folded into the old one.
TEST(IdentityTracker, AnObjectThatMovedUnseenIsFoldedOnceSomethingElseStandsInItsPlace) {
  const Eigen::Vector3d place(-0.3, 0, 1.5);
  CameraIntrinsics k;
  WallScene(2000, 0, 0, 0, 0, &k);
  const int u = static_cast<int>(k.fx * place.x() / place.z() + k.cx), v = static_cast<int>(k.cy);
  const PointCloud taken = WallScene(1450, u - 20, u + 20, v - 20, v + 20, &k);  // something stands there
  const Observation other = MugOfAnotherColour(place + Eigen::Vector3d(0.01, 0, 0));
  for (const bool look_alike : {false, true}) {
    IdentityTracker tracker(ResolverParams{});
    const std::string old = tracker.Track(FrameAt(0, {Mug(place)})).observations[0].identity;
    const Observation moved = Mug({0.3, -0.2, 1.5});
    std::string young;
    for (int f = 1; f <= 3; ++f) young = tracker.Track(FrameAt(f, {moved})).observations[0].identity;
    ASSERT_NE(young, old);
    const Observation in_place = look_alike ? Mug(place + Eigen::Vector3d(0.01, 0, 0)) : other;
    const TrackResult r = tracker.Track(FrameAt(4, {moved, in_place}, &taken, k));
    if (look_alike) {
      // A mug in its place: it may be the old one; nothing is folded.
      EXPECT_TRUE(r.folded.empty());
      EXPECT_EQ(r.observations[1].identity, old);
      EXPECT_EQ(r.observations[0].identity, young);
      continue;
    }
    ASSERT_EQ(r.folded.size(), 1u);
    EXPECT_EQ(r.folded[0], std::make_pair(young, old));
    EXPECT_EQ(r.observations[0].identity, old);
    EXPECT_TRUE(r.observations[1].is_new);
    EXPECT_NE(r.observations[1].identity, old);
    EXPECT_EQ(tracker.beliefs().size(), 2u);
  }
}

TEST(CheckPlace, EmptyOnlyWhenTheSensorSeesThroughThePlace) {
  CameraIntrinsics k;
  const PointCloud empty = WallScene(2000, 0, 0, 0, 0, &k);
  const Eigen::Vector3d extent(0.1, 0.1, 0.1);
  const Eigen::Vector4d upright(0, 0, 0, 1);
  const Eigen::Isometry3d identity = Eigen::Isometry3d::Identity();
  EXPECT_EQ(CheckPlace(empty, k, identity, {0, 0, 1.5}, extent, upright), PlaceView::kEmpty);
  // The box is there (its front at 1.45 m covers pixels 140-180 × 100-140).
  const PointCloud occupied = WallScene(1450, 140, 180, 100, 140, &k);
  EXPECT_EQ(CheckPlace(occupied, k, identity, {0, 0, 1.5}, extent, upright), PlaceView::kOccupied);
  // Something in front of the place hides it: not empty either.
  const PointCloud hidden = WallScene(900, 100, 220, 60, 180, &k);
  EXPECT_EQ(CheckPlace(hidden, k, identity, {0, 0, 1.5}, extent, upright), PlaceView::kOccupied);
  // Behind the camera or outside the image: unknown.
  EXPECT_EQ(CheckPlace(empty, k, identity, {0, 0, -1.5}, extent, upright), PlaceView::kUnknown);
  EXPECT_EQ(CheckPlace(empty, k, identity, {4, 0, 1.5}, extent, upright), PlaceView::kUnknown);
  // The intrinsics estimated from the cloud itself agree.
  const auto estimated = EstimateIntrinsics(empty);
  ASSERT_TRUE(estimated);
  EXPECT_NEAR(estimated->fx, k.fx, 0.5);
  EXPECT_NEAR(estimated->cx, k.cx, 0.5);
  EXPECT_NEAR(estimated->cy, k.cy, 0.5);
}

// The camera at `eye` looking at the centre of a 10 x 10 cm box `height`
// tall standing at the world origin on a table at z = 0 (z up); x right,
// y down, z forward.
Eigen::Isometry3d CameraLookingAtTheBox(const Eigen::Vector3d& eye, double height = 0.12) {
  const Eigen::Vector3d forward = (Eigen::Vector3d(0, 0, height / 2) - eye).normalized();
  const Eigen::Vector3d right = forward.cross(Eigen::Vector3d::UnitZ()).normalized();
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() << right, forward.cross(right), forward;
  pose.translation() = eye;
  return pose;
}

// What that camera sees of the table, with or without the box; depth by
// ray casting.
PointCloud TableScene(const Eigen::Isometry3d& camera_to_world, bool with_box, CameraIntrinsics* k_out,
                      double height = 0.12) {
  const CameraIntrinsics k = synth::KinectIntrinsics(320, 240);
  const Eigen::Vector3d eye = camera_to_world.translation();
  const Eigen::Vector3d lo(-0.05, -0.05, 0), hi(0.05, 0.05, height);
  Image depth(320, 240, PixelFormat::kMono16);
  for (int v = 0; v < 240; ++v) {
    for (int u = 0; u < 320; ++u) {
      const Eigen::Vector3d ray = camera_to_world.linear() * Eigen::Vector3d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1);
      double t = ray.z() < 0 ? -eye.z() / ray.z() : 0;  // the table
      if (with_box) {                                     // slab test against the box
        double t0 = 0, t1 = 1e9;
        for (int a = 0; a < 3; ++a) {
          const double ta = (lo[a] - eye[a]) / ray[a], tb = (hi[a] - eye[a]) / ray[a];
          t0 = std::max(t0, std::min(ta, tb));
          t1 = std::min(t1, std::max(ta, tb));
        }
        if (t0 <= t1 && t0 > 0) t = t0;
      }
      depth.row<std::uint16_t>(v)[u] = static_cast<std::uint16_t>(std::lround(1000 * t));
    }
  }
  *k_out = k;
  return CloudFromDepth(depth, k);
}

// Without camera poses a belief lives in the first camera's frame, whose
// axes are not the box's (its z is that camera's depth, not up). Seen by a
// camera that has since gone a quarter round the table, samples along the
// frame's axes drop below the box's centre and meet the table just behind
// an empty place, which then looks occupied; the box's own axes keep them
// at its middle and above.
TEST(CheckPlace, SamplesFollowTheBoxAxesInAnotherCamerasFrame) {
  CameraIntrinsics k;
  const Eigen::Isometry3d first = CameraLookingAtTheBox({0, -1.0, 0.6});
  const Eigen::Isometry3d now = CameraLookingAtTheBox({-1.0, 0, 0.6});
  const PointCloud empty = TableScene(now, false, &k);
  const PointCloud occupied = TableScene(now, true, &k);
  // The belief as the first camera's frame holds it.
  const Eigen::Vector3d centre = first.inverse() * Eigen::Vector3d(0, 0, 0.06);
  const Eigen::Quaterniond axes(first.inverse().linear());
  const Eigen::Vector4d orientation(axes.x(), axes.y(), axes.z(), axes.w());
  const Eigen::Vector3d extent(0.1, 0.1, 0.12);
  const Eigen::Isometry3d first_to_now = now.inverse() * first;
  // No doubt, and the doubt of a pose estimated from the scene (3 sigma of 2.7 cm).
  for (const double slack : {0.0, 0.08}) {
    SCOPED_TRACE(slack);
    EXPECT_EQ(CheckPlace(empty, k, first_to_now, centre, extent, orientation, slack), PlaceView::kEmpty);
    EXPECT_EQ(CheckPlace(occupied, k, first_to_now, centre, extent, orientation, slack), PlaceView::kOccupied);
  }
}

// A low object's empty place lies a few centimetres in front of the table
// seen through it: within the doubt of a pose estimated from the scene.
// That the rays through the box's middle reach its lowest quarter (the
// support beneath it) says the box is not there whatever the doubt.
TEST(CheckPlace, ALowObjectsPlaceIsSeenEmptyThroughTheTableBeneathIt) {
  CameraIntrinsics k;
  const double height = 0.05;
  const Eigen::Isometry3d camera = CameraLookingAtTheBox({0, -1.2, 0.6}, height);
  const PointCloud empty = TableScene(camera, false, &k, height);
  const PointCloud occupied = TableScene(camera, true, &k, height);
  const Eigen::Isometry3d world_to_camera = camera.inverse();
  const Eigen::Vector3d centre(0, 0, height / 2), extent(0.1, 0.1, height);
  const Eigen::Vector4d upright(0, 0, 0, 1);
  for (const double slack : {0.0, 0.08}) {
    SCOPED_TRACE(slack);
    EXPECT_EQ(CheckPlace(empty, k, world_to_camera, centre, extent, upright, slack), PlaceView::kEmpty);
    EXPECT_EQ(CheckPlace(occupied, k, world_to_camera, centre, extent, upright, slack), PlaceView::kOccupied);
  }
  // Seen from below (a box whose z points down), the support test is off:
  // nothing is beneath a box seen from under it.
  const Eigen::Vector4d upside_down(1, 0, 0, 0);
  EXPECT_EQ(CheckPlace(occupied, k, world_to_camera, centre, extent, upside_down, 0.08), PlaceView::kOccupied);
}

// One frame of the wall scene with, optionally, the box and its hypothesis.
Cas WallFrame(bool with_box, const Eigen::Isometry3d& camera_to_world, std::int64_t stamp) {
  CameraIntrinsics k;
  Cas cas;
  cas.cloud() = with_box ? WallScene(1450, 140, 180, 100, 140, &k) : WallScene(2000, 0, 0, 0, 0, &k);
  cas.intrinsics() = k;
  cas.camera_to_world() = camera_to_world;
  cas.set_stamp_ns(stamp);
  cas.set_frame_id("f" + std::to_string(stamp));
  if (with_box) {
    std::vector<int> indices;
    for (int v = 100; v < 140; ++v) {
      for (int u = 140; u < 180; ++u) indices.push_back(v * 320 + u);
    }
    Hypothesis& h = cas.AddHypothesis(std::move(indices), Roi{140, 100, 40, 40});
    OrientedBox box;
    box.position = Eigen::Vector3f(0, 0, 1.5);
    box.centroid = box.position;
    box.extent = Eigen::Vector3f(0.1, 0.1, 0.1);
    cas.Annotate(h, box);
  }
  return cas;
}

// A frame without a camera pose holding one box hypothesis per position
// (sensor frame), all alike.
Cas BoxesFrame(const std::vector<Eigen::Vector3f>& positions, std::int64_t stamp) {
  CameraIntrinsics k;
  Cas cas;
  cas.cloud() = WallScene(2000, 0, 0, 0, 0, &k);
  cas.intrinsics() = k;
  cas.set_stamp_ns(stamp);
  for (std::size_t n = 0; n < positions.size(); ++n) {
    std::vector<int> indices;
    for (int u = 0; u < 10; ++u) indices.push_back(static_cast<int>(100 * 320 + 40 * n + u + 20));
    Hypothesis& h = cas.AddHypothesis(std::move(indices), Roi{static_cast<int>(40 * n + 20), 100, 10, 1});
    OrientedBox box;
    box.position = positions[n];
    box.centroid = box.position;
    box.extent = Eigen::Vector3f(0.1, 0.1, 0.1);
    cas.Annotate(h, box);
  }
  return cas;
}

// What a user sees of the tracker's doubts: a warning in the frame when
// the camera's motion cannot be estimated, and the remembered objects a
// new one may be.
TEST(IdentityResolution, WithoutPosesAndAgreeingObjectsTheFrameWarnsAndNamesTheCandidates) {
  testing::AnnotatorRunner runner("IdentityResolution");
  Cas first = BoxesFrame({{-0.3f, 0.1f, 1.5f}, {0.3f, 0.1f, 1.5f}}, 1);
  ASSERT_TRUE(runner.Process(first).ok());
  EXPECT_TRUE(first.warnings().empty());
  const std::set<std::string> remembered = {first.hypotheses()[0].Find<ObjectIdentity>()->object_id,
                                            first.hypotheses()[1].Find<ObjectIdentity>()->object_id};
  ASSERT_EQ(remembered.size(), 2u);
  // One look-alike, elsewhere: nothing to estimate the motion from.
  Cas second = BoxesFrame({{0.0f, 0.1f, 2.2f}}, 2);
  ASSERT_TRUE(runner.Process(second).ok());
  ASSERT_EQ(second.warnings().size(), 1u);
  EXPECT_EQ(second.warnings()[0].step, "IdentityResolution");
  EXPECT_NE(second.warnings()[0].message.find("could not be estimated from the scene"), std::string::npos)
      << second.warnings()[0].message;
  const Hypothesis& h = second.hypotheses()[0];
  EXPECT_EQ(remembered.count(h.Find<ObjectIdentity>()->object_id), 0u);  // a new object, not a guess
  const auto* candidates = h.Find<IdentityCandidates>();
  ASSERT_NE(candidates, nullptr);
  EXPECT_EQ(std::set<std::string>(candidates->object_ids.begin(), candidates->object_ids.end()), remembered);
  ASSERT_EQ(candidates->probabilities.size(), 2u);
  EXPECT_NEAR(candidates->probabilities[0] + candidates->probabilities[1] + candidates->new_probability, 1.0f, 1e-4f);
}

std::string IdentityOf(const Cas& cas) {
  const auto* id = cas.hypotheses().at(0).Find<ObjectIdentity>();
  return id ? id->object_id : "";
}

std::map<std::string, std::string> States(PerceptualMemory& memory) {
  std::map<std::string, std::string> out;
  for (const auto& o : memory.ListObjects()) out[o.id] = o.state;
  return out;
}

// The scenario of the next two tests, against the memory at `uri`.
void GoneOnlyWhenVisibleAndContinuedAfterARestart(const std::string& uri) {
  const std::string params = "{memory: '" + uri + "'}";
  const std::string& db = uri;
  const Eigen::Isometry3d looking = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d away = Eigen::Isometry3d::Identity();
  away.rotate(Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitY()));  // the place is behind the camera
  std::string id;
  {
    testing::AnnotatorRunner runner("IdentityResolution", params);
    Cas first = WallFrame(true, looking, 1);
    ASSERT_TRUE(runner.Process(first).ok());
    id = IdentityOf(first);
    ASSERT_FALSE(id.empty());
    Cas second = WallFrame(true, looking, 2);
    ASSERT_TRUE(runner.Process(second).ok());
    EXPECT_EQ(IdentityOf(second), id);  // a static scene keeps its identity
    EXPECT_GT(second.hypotheses()[0].annotations().back().confidence, 0.9f);

    Cas turned = WallFrame(false, away, 3);  // not seen, and its place not visible
    ASSERT_TRUE(runner.Process(turned).ok());
    auto memory = OpenMemory(db);
    EXPECT_EQ(States(*memory), (std::map<std::string, std::string>{{id, "occluded"}}));
    Cas taken = WallFrame(false, looking, 4);  // its place visible, and empty
    ASSERT_TRUE(runner.Process(taken).ok());
    EXPECT_EQ(States(*memory), (std::map<std::string, std::string>{{id, "gone"}}));
  }
  // A new run with the same memory: the object put back is the same object.
  testing::AnnotatorRunner again("IdentityResolution", params);
  Cas back = WallFrame(true, looking, 5);
  ASSERT_TRUE(again.Process(back).ok());
  EXPECT_EQ(IdentityOf(back), id);
  const auto objects = OpenMemory(db)->ListObjects();
  ASSERT_EQ(objects.size(), 1u);
  EXPECT_EQ(objects[0].state, "present");
  EXPECT_EQ(objects[0].first_seen_ns, 1);
  EXPECT_EQ(objects[0].last_seen_ns, 5);
  ObjectBelief belief;
  DecodeFeatures(objects[0].document.data(), objects[0].document.size(), belief);
  EXPECT_EQ(belief.sightings, 3);
  EXPECT_EQ(belief.recent_frames, (std::vector<std::string>{"f1", "f2", "f5"}));
  EXPECT_NEAR(belief.position.z(), 1.5, 1e-6);
}

// The box turns up behind the camera's first view while its place is out
// of sight: a new identity. Once its old place is seen empty and the box
// is seen again, the new identity is folded into the old one: the frame
// names the former id, and the memory holds one object under the old id.
TEST(IdentityResolution, ALateMergeNamesTheFormerIdentityAndTheMemoryKeepsOneObject) {
  const std::string uri = "sqlite:" + test::TempDir("identity_fold") + "/mem.db";
  testing::AnnotatorRunner runner("IdentityResolution", "{memory: '" + uri + "'}");
  const Eigen::Isometry3d looking = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d away = Eigen::Isometry3d::Identity();
  away.rotate(Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitY()));  // the first place is behind
  Cas first = WallFrame(true, looking, 1);
  ASSERT_TRUE(runner.Process(first).ok());
  const std::string old = IdentityOf(first);
  std::string young;
  for (std::int64_t stamp = 2; stamp <= 4; ++stamp) {
    Cas elsewhere = WallFrame(true, away, stamp);  // 3 m from where it stood
    ASSERT_TRUE(runner.Process(elsewhere).ok());
    if (stamp == 2) young = IdentityOf(elsewhere);
    EXPECT_EQ(IdentityOf(elsewhere), young);
    EXPECT_EQ(elsewhere.hypotheses()[0].Find<IdentityAliases>(), nullptr);
  }
  ASSERT_NE(young, old);
  EXPECT_EQ(OpenMemory(uri)->ListObjects().size(), 2u);
  Cas empty_place = WallFrame(false, looking, 5);
  ASSERT_TRUE(runner.Process(empty_place).ok());
  Cas again = WallFrame(true, away, 6);
  ASSERT_TRUE(runner.Process(again).ok());
  EXPECT_EQ(IdentityOf(again), old);
  const auto* aliases = again.hypotheses()[0].Find<IdentityAliases>();
  ASSERT_NE(aliases, nullptr);
  EXPECT_EQ(aliases->object_ids, (std::vector<std::string>{young}));
  const auto objects = OpenMemory(uri)->ListObjects();
  ASSERT_EQ(objects.size(), 1u);
  EXPECT_EQ(objects[0].id, old);
  EXPECT_EQ(objects[0].aliases, (std::vector<std::string>{young}));
  EXPECT_EQ(objects[0].state, "present");
  EXPECT_EQ(objects[0].first_seen_ns, 1);
  EXPECT_EQ(objects[0].last_seen_ns, 6);
  ObjectBelief belief;
  DecodeFeatures(objects[0].document.data(), objects[0].document.size(), belief);
  EXPECT_EQ(belief.sightings, 5);
  // A new run over the same memory carries on under the old identity.
  testing::AnnotatorRunner next("IdentityResolution", "{memory: '" + uri + "'}");
  Cas later = WallFrame(true, away, 7);
  ASSERT_TRUE(next.Process(later).ok());
  EXPECT_EQ(IdentityOf(later), old);
  ASSERT_NE(later.hypotheses()[0].Find<IdentityAliases>(), nullptr);
}

TEST(IdentityResolution, GoneOnlyWhenItsPlaceWasVisibleAndTheMemoryContinuesAfterARestart) {
  GoneOnlyWhenVisibleAndContinuedAfterARestart("sqlite:" + test::TempDir("identity_memory") + "/mem.db");
}

// A memory written before beliefs counted the views that saw their tops
// (percas.ObjectBelief version 1, without tops_seen) opens, and its objects
// keep their identities.
TEST(IdentityResolution, AMemoryOfVersionOneBeliefsStillOpensAndContinues) {
  const std::string uri = "sqlite:" + test::TempDir("identity_belief_v1") + "/mem.db";
  const std::string params = "{memory: '" + uri + "'}";
  std::string id;
  {
    testing::AnnotatorRunner runner("IdentityResolution", params);
    Cas first = WallFrame(true, Eigen::Isometry3d::Identity(), 1);
    ASSERT_TRUE(runner.Process(first).ok());
    id = IdentityOf(first);
  }
  {
    auto memory = OpenMemory(uri);
    StoredObject stored = memory->ListObjects().at(0);
    bson_t current;
    ASSERT_TRUE(bson_init_static(&current, stored.document.data(), stored.document.size()));
    ASSERT_TRUE(bson_has_field(&current, "tops_seen"));
    bson_t old = BSON_INITIALIZER;
    bson_copy_to_excluding_noinit(&current, &old, "tops_seen", nullptr);
    stored.document.assign(bson_get_data(&old), bson_get_data(&old) + old.len);
    bson_destroy(&old);
    memory->PutObject(stored);
  }
  testing::AnnotatorRunner again("IdentityResolution", params);
  Cas second = WallFrame(true, Eigen::Isometry3d::Identity(), 2);
  ASSERT_TRUE(again.Process(second).ok());
  EXPECT_EQ(IdentityOf(second), id);
  const auto objects = OpenMemory(uri)->ListObjects();
  ASSERT_EQ(objects.size(), 1u);
  ObjectBelief belief;
  DecodeFeatures(objects[0].document.data(), objects[0].document.size(), belief);
  EXPECT_EQ(belief.sightings, 2);
  EXPECT_LE(belief.tops_seen, 1);  // the first sighting's was not stored
}

TEST(IdentityResolution, TheBeliefStateLivesInAMongoDbToo) {
  const std::string uri = test::TestDatabaseUri("identity");
  if (uri.empty()) GTEST_SKIP() << "PERCAS_TEST_MONGODB_URI is not set (scripts/test.sh starts a server and sets it)";
  GoneOnlyWhenVisibleAndContinuedAfterARestart(uri);
}

// The run lends its memory and clock as services (percas run --memory):
// no parameter names the memory, and the annotator opens nothing itself.
TEST(IdentityResolution, KeepsTheBeliefStateInTheRunsMemoryAndTimesItByTheRunsClock) {
  const std::string db = "sqlite:" + test::TempDir("identity_services") + "/mem.db";
  auto memory = OpenMemory(db);
  Services services;
  services.memory = memory.get();
  services.clock_ns = [] { return std::int64_t{1'700'000'000'000'000'000}; };
  testing::AnnotatorRunner runner("IdentityResolution");
  runner.set_services(services);
  Cas cas = WallFrame(true, Eigen::Isometry3d::Identity(), 0);  // no stamp: the clock's time
  ASSERT_TRUE(runner.Process(cas).ok());
  const auto objects = memory->ListObjects();
  ASSERT_EQ(objects.size(), 1u);
  EXPECT_EQ(objects[0].id, IdentityOf(cas));
  EXPECT_EQ(objects[0].first_seen_ns, 1'700'000'000'000'000'000);
  EXPECT_EQ(objects[0].id.substr(0, 13), "obj-6553f100-");  // 1.7e9 s, the clock's second

  // Without the service the same step keeps beliefs for this run only.
  testing::AnnotatorRunner alone("IdentityResolution");
  Cas other = WallFrame(true, Eigen::Isometry3d::Identity(), 7);
  ASSERT_TRUE(alone.Process(other).ok());
  EXPECT_EQ(memory->ListObjects().size(), 1u);
}

// A database that stalls (here: another connection holding SQLite's write
// lock, as a frozen MongoDB server does for a network store) used to stall
// the frame: the belief write ran in Process. Through the run's writer it
// waits on the writer thread, and is stored once the database is back.
TEST(IdentityResolution, BeliefWritesWaitOnTheRunsWriterNotOnTheFrame) {
  const std::string path = test::TempDir("identity_async") + "/mem.db";
  auto memory = OpenMemory("sqlite:" + path);
  MemoryRecorderOptions recording;
  recording.writer.capacity = 16;
  MemoryRecorder recorder(*memory, recording);
  Services services;
  services.memory = memory.get();
  services.put_object = [&recorder](const StoredObject& o) { recorder.RecordObject(o); };
  testing::AnnotatorRunner runner("IdentityResolution");
  runner.set_services(services);
  Cas first = WallFrame(true, Eigen::Isometry3d::Identity(), 1'000'000'000);
  ASSERT_TRUE(runner.Process(first).ok());

  sqlite3* lock = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &lock), SQLITE_OK);
  sqlite3_busy_timeout(lock, 10000);  // the first sighting may be being written
  ASSERT_EQ(sqlite3_exec(lock, "BEGIN EXCLUSIVE", nullptr, nullptr, nullptr), SQLITE_OK);
  Cas second = WallFrame(true, Eigen::Isometry3d::Identity(), 2'000'000'000);
  const Status status = runner.Process(second);  // synchronous, it failed: "database is locked"
  EXPECT_TRUE(status.ok()) << status.message();
  EXPECT_EQ(IdentityOf(second), IdentityOf(first));
  // While the lock is held the second sighting is not stored (the lock's
  // holder reads what is committed).
  std::int64_t last_seen_while_locked = -1;
  sqlite3_exec(
      lock, "SELECT coalesce(max(last_seen_ns), 0) FROM objects",
      [](void* out, int, char** values, char**) {
        *static_cast<std::int64_t*>(out) = std::atoll(values[0]);
        return 0;
      },
      &last_seen_while_locked, nullptr);
  EXPECT_LT(last_seen_while_locked, 2'000'000'000);
  ASSERT_EQ(sqlite3_exec(lock, "COMMIT", nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(lock);

  const AsyncWriterSummary written = recorder.Close();
  EXPECT_EQ(written.objects_failed, 0u);
  EXPECT_EQ(written.objects_stored, 2u);  // one write per sighting
  const auto objects = memory->ListObjects();
  ASSERT_EQ(objects.size(), 1u);
  EXPECT_EQ(objects[0].id, IdentityOf(second));
  EXPECT_EQ(objects[0].last_seen_ns, 2'000'000'000);
}

TEST(IdentityResolution, ABadMemoryIsANamedError) {
  testing::AnnotatorRunner runner("IdentityResolution", "{memory: 'sqlite:/nonexistent-dir/x.db'}");
  Cas cas = WallFrame(true, Eigen::Isometry3d::Identity(), 1);
  const Status status = runner.Process(cas);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("parameter memory: /nonexistent-dir/x.db"), std::string::npos) << status.message();
}

// The shipped pipeline over a generated sequence: an orbiting camera, a
// static table. Every object keeps one identity; no identity holds two.
TEST(IdentityResolution, AStaticSceneSeenFromAMovingCameraKeepsEveryIdentity) {
  Registry registry;
  registry.LoadDefaultPlugins();
  const auto config = LoadPipeline(test::SourceDir() + "/pipelines/tabletop.yaml", registry,
                                   {"planes.min_inliers=500", "clusters.min_points=30", "flat_objects.min_points=30"});
  Engine engine(config, registry);
  synth::SequenceOptions options;
  options.width = 320;
  options.height = 240;
  options.frames = 10;
  options.initial_objects = 5;
  options.event_every = 0;
  options.orbit = 0.8;
  const synth::Sequence sequence = synth::RandomSequence(11, options);
  std::map<std::string, std::set<std::string>> identities_of_truth, truths_of_identity;
  for (std::size_t f = 0; f < sequence.frames.size(); ++f) {
    synth::RenderedFrame frame = synth::Render(sequence.frames[f]);
    Cas cas;
    cas.cloud() = frame.cloud;
    cas.camera_to_world() = frame.spec.camera_to_world;
    cas.set_frame_index(f);
    engine.Process(cas);
    for (const auto& h : cas.hypotheses()) {
      const auto* id = h.Find<ObjectIdentity>();
      const auto label = synth::MajorityLabelOf(frame.labels, h.indices());
      if (!id || label.label < synth::kFirstObjectLabel) continue;
      const std::string truth = frame.spec.objects.at(label.label - synth::kFirstObjectLabel).id;
      identities_of_truth[truth].insert(id->object_id);
      truths_of_identity[id->object_id].insert(truth);
    }
  }
  EXPECT_GE(identities_of_truth.size(), 4u);
  for (const auto& [truth, ids] : identities_of_truth) EXPECT_EQ(ids.size(), 1u) << truth;
  for (const auto& [id, truths] : truths_of_identity) EXPECT_EQ(truths.size(), 1u) << id;
}

// Real frames of a still scene (a Kinect, 0.25 s apart): every object of
// a thousand points or more in the last frame is one the first frame saw.
// The segmentation splits one of them differently in each frame (a 0.23
// and a 0.25 m piece, then the whole object, 0.31 m), and the whole view
// became a second identity when the pieces' tops counted as its top.
TEST(IdentityResolution, RealFramesOfAStillSceneKeepTheirIdentitiesThroughPieces) {
  PERCAS_REQUIRE_SHARED(dir, "real/pcl/grabber_sequences/pcd");
  Registry registry;
  registry.LoadDefaultPlugins();
  Engine engine(LoadPipeline(test::SourceDir() + "/pipelines/tabletop.yaml", registry), registry);
  PcdSource source({dir});
  ASSERT_EQ(source.size(), 3u);
  std::set<std::string> first_seen;
  for (std::size_t f = 0; f < source.size(); ++f) {
    Cas cas = source.Read(f);
    engine.Process(cas);
    int large = 0;
    for (const auto& h : cas.hypotheses()) {
      const auto* id = h.Find<ObjectIdentity>();
      ASSERT_NE(id, nullptr);
      if (f == 0) first_seen.insert(id->object_id);
      if (h.indices().size() < 1000) continue;
      ++large;
      EXPECT_EQ(first_seen.count(id->object_id), 1u) << "frame " << f << ": " << h.indices().size() << " points";
    }
    EXPECT_GE(large, 4) << "frame " << f;
  }
}

// A VGA camera orbiting a static table in `frames` frames.
synth::Sequence StaticOrbit(int frames, std::uint64_t seed) {
  synth::SequenceOptions options;
  options.frames = frames;
  options.event_every = 0;
  return synth::RandomSequence(seed, options);
}

// The camera's motion between two rendered frames of an orbit, from their
// image features alone, against the true poses.
TEST(FeatureMotion, RecoversTheCameraMotionBetweenTwoFramesOfAnOrbit) {
  const synth::Sequence sequence = StaticOrbit(30, 21);
  FeatureMotionOptions fm;
  int checked = 0;
  for (const int f : {3, 11, 20}) {
    const synth::RenderedFrame a = synth::Render(sequence.frames[static_cast<std::size_t>(f)]);
    const synth::RenderedFrame b = synth::Render(sequence.frames[static_cast<std::size_t>(f + 1)]);
    const FeatureMotion motion = EstimateFeatureMotion(ExtractSceneFeatures(a.cloud, fm), ExtractSceneFeatures(b.cloud, fm), fm);
    ASSERT_TRUE(motion.ok) << "frame " << f << ": " << motion.inliers << " of " << motion.matches << " matches agree";
    const Eigen::Isometry3d truth = a.spec.camera_to_world.inverse() * b.spec.camera_to_world;
    const Eigen::Isometry3d error = truth.inverse() * motion.current_to_previous;
    EXPECT_LT(error.translation().norm(), 0.01) << "frame " << f;
    EXPECT_LT(Eigen::AngleAxisd(error.linear()).angle(), 0.5 * std::numbers::pi / 180) << "frame " << f;
    EXPECT_GT(truth.translation().norm(), 0.02) << "frame " << f;  // the camera did move
    ++checked;
  }
  EXPECT_EQ(checked, 3);
}

TEST(FeatureMotion, FramesOfDifferentScenesOrWithoutTextureGiveNoMotion) {
  FeatureMotionOptions fm;
  const synth::RenderedFrame a = synth::Render(StaticOrbit(2, 21).frames[0]);
  const synth::RenderedFrame other = synth::Render(StaticOrbit(2, 5).frames[0]);
  EXPECT_FALSE(EstimateFeatureMotion(ExtractSceneFeatures(a.cloud, fm), ExtractSceneFeatures(other.cloud, fm), fm).ok);
  PointCloud blank = a.cloud;
  for (auto& c : blank.colors()) c = Rgb{128, 128, 128};
  const SceneFeatures none = ExtractSceneFeatures(blank, fm);
  EXPECT_TRUE(none.points.empty());
  EXPECT_FALSE(EstimateFeatureMotion(none, none, fm).ok);
}

// Real frames: a hand-held RGB-D camera around a dining table, whose poses
// come from the dataset's own visual odometry. Between frames the camera
// moves 0.23-0.73 m and turns 4-26 degrees, more than at 30 Hz: the pairs
// too far apart must say so, and a motion given must be right (with 200
// RANSAC draws and no more, the last pair's motion was 16 cm off).
TEST(FeatureMotion, RealFramesAgreeWithTheDatasetsOdometryOrGiveNone) {
  PERCAS_REQUIRE_SHARED(dir, "real/slambook-dining");
  RgbdSource source(dir);
  ASSERT_EQ(source.size(), 5u);
  FeatureMotionOptions fm;
  std::vector<Cas> frames;
  for (std::size_t f = 0; f < source.size(); ++f) frames.push_back(source.Read(f));
  int given = 0;
  for (std::size_t f = 0; f + 1 < frames.size(); ++f) {
    const Cas& a = frames[f];
    const Cas& b = frames[f + 1];
    const FeatureMotion motion =
        EstimateFeatureMotion(ExtractSceneFeatures(*a.cloud(), fm), ExtractSceneFeatures(*b.cloud(), fm), fm);
    const Eigen::Isometry3d truth = a.camera_to_world()->inverse() * *b.camera_to_world();
    const Eigen::Isometry3d error = truth.inverse() * motion.current_to_previous;
    if (!motion.ok) continue;
    ++given;
    EXPECT_LT(error.translation().norm(), 0.05) << "frames " << f << "-" << f + 1;
    EXPECT_LT(Eigen::AngleAxisd(error.linear()).angle(), std::numbers::pi / 180) << "frames " << f << "-" << f + 1;
  }
  EXPECT_EQ(given, 1);  // frames 3-4, 0.23 m apart; the others are 0.4-0.7 m apart
}

// Chained over 40 frames of an orbit, the motions drift little: each is
// unbiased (a loose inlier distance let RANSAC settle on motions about half
// the true one, which drifted 0.75 m and 40° over these frames).
TEST(FeatureMotion, ChainedOverAnOrbitTheMotionsDriftLittle) {
  const synth::Sequence sequence = StaticOrbit(60, 21);
  FeatureMotionOptions fm;
  Eigen::Isometry3d chain = Eigen::Isometry3d::Identity(), first, last;
  SceneFeatures previous;
  double step_error = 0;
  int steps = 0;
  for (int f = 0; f < 40; ++f) {
    const synth::RenderedFrame frame = synth::Render(sequence.frames[static_cast<std::size_t>(f)]);
    SceneFeatures current = ExtractSceneFeatures(frame.cloud, fm);
    if (f == 0) {
      first = frame.spec.camera_to_world;
    } else {
      const FeatureMotion motion = EstimateFeatureMotion(previous, current, fm);
      ASSERT_TRUE(motion.ok) << "frame " << f;
      chain = chain * motion.current_to_previous;
      const Eigen::Isometry3d truth = last.inverse() * frame.spec.camera_to_world;
      step_error += (truth.inverse() * motion.current_to_previous).translation().norm();
      ++steps;
    }
    previous = std::move(current);
    last = frame.spec.camera_to_world;
  }
  const Eigen::Isometry3d drift = (first.inverse() * last).inverse() * chain;
  EXPECT_LT(step_error / steps, 0.005);
  EXPECT_LT(drift.translation().norm(), 0.1);
  EXPECT_LT(Eigen::AngleAxisd(drift.linear()).angle(), 5.0 * std::numbers::pi / 180);
}

// Without camera poses, the camera orbiting fast past few objects: too few
// agree for the objects' own motion estimate on many frames, and the image
// features carry it over them.
TEST(IdentityResolution, WithoutPosesImageFeaturesCarryTheMotionWhereTooFewObjectsAgree) {
  Registry registry;
  registry.LoadDefaultPlugins();
  synth::SequenceOptions options;
  options.width = 320;  // small images: each keypoint's point is less certain
  options.height = 240;
  options.frames = 16;
  options.initial_objects = 3;
  options.event_every = 0;
  options.orbit = 2.4;
  const synth::Sequence sequence = synth::RandomSequence(12, options);
  struct Outcome {
    std::size_t identities = 0, warnings = 0;
    bool merged = false;
  };
  const auto run = [&](bool features) {
    const auto config = LoadPipeline(test::SourceDir() + "/pipelines/tabletop.yaml", registry,
                                     {"planes.min_inliers=500", "clusters.min_points=30", "flat_objects.min_points=30",
                                      std::string("identity.feature_motion=") + (features ? "true" : "false")});
    Engine engine(config, registry);
    std::map<std::string, std::set<std::string>> truths_of_identity;
    Outcome out;
    for (std::size_t f = 0; f < sequence.frames.size(); ++f) {
      synth::RenderedFrame frame = synth::Render(sequence.frames[f]);
      Cas cas;
      cas.cloud() = frame.cloud;
      cas.set_frame_index(f);
      engine.Process(cas);
      for (const auto& w : cas.warnings()) out.warnings += w.step == "identity";
      for (const auto& h : cas.hypotheses()) {
        const auto* id = h.Find<ObjectIdentity>();
        const auto label = synth::MajorityLabelOf(frame.labels, h.indices());
        if (!id || label.label < synth::kFirstObjectLabel) continue;
        truths_of_identity[id->object_id].insert(frame.spec.objects.at(label.label - synth::kFirstObjectLabel).id);
      }
    }
    out.identities = truths_of_identity.size();
    for (const auto& [id, truths] : truths_of_identity) out.merged |= truths.size() > 1;
    return out;
  };
  const Outcome with = run(true), without = run(false);
  EXPECT_FALSE(with.merged);
  EXPECT_EQ(with.warnings, 0u);
  EXPECT_LE(with.identities, 4u);  // 3 objects; a fragment may be a fourth
  EXPECT_GT(without.warnings, 0u) << "the scene no longer needs the features; make it harder";
  EXPECT_GT(without.identities, with.identities);
}

// What a user runs: a generated sequence through `percas run --memory`,
// identities in the JSON output, the objects and their states listed.
TEST(IdentityResolution, PercasRunWritesIdentitiesAndTheMemoryListsTheObjects) {
  const std::string dir = test::TempDir("identity_cli");
  ASSERT_EQ(test::RunTool("percas", {"synth", "--sequence", "--out", dir + "/seq", "-n", "6", "--width", "320",
                                     "--height", "240", "--min-objects", "4", "--event-every", "3", "--seed", "5"})
                .exit_code,
            0);
  const auto run = test::RunTool("percas", {"run", test::SourceDir() + "/pipelines/tabletop_rgbd.yaml", "--input",
                                            dir + "/seq/rgbd", "--memory", "sqlite:" + dir + "/mem.db", "-q", "--set",
                                            "planes.min_inliers=500", "--set", "clusters.min_points=30", "-o",
                                            dir + "/out.jsonl"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const std::string json = test::ReadTextFile(dir + "/out.jsonl");
  EXPECT_NE(json.find("\"identity\":\"obj-"), std::string::npos) << json.substr(0, 500);
  EXPECT_EQ(json.find("\"identity\":null"), std::string::npos);
  const auto listed = test::RunTool("percas", {"memory", "ls", "--objects", dir + "/mem.db"});
  ASSERT_EQ(listed.exit_code, 0) << listed.err;
  EXPECT_NE(listed.out.find("present"), std::string::npos) << listed.out;
  const auto objects = OpenMemory(dir + "/mem.db")->ListObjects();
  EXPECT_GE(objects.size(), 3u);
  EXPECT_LE(objects.size(), 8u);
}

}  // namespace
}  // namespace percas::annotators::identity
