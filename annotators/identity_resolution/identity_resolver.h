#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "percas/cas/camera_intrinsics.h"
#include "percas/cas/point_cloud.h"
#include "percas/typesystem/object_belief.h"

namespace percas::annotators::identity {

// What one hypothesis of this frame says about its object, in the frame the
// beliefs use (world when the camera pose is known, else sensor).
struct Observation {
  PositionFrame frame = PositionFrame::kWorld;         // beliefs in another frame are never matched
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // box centre
  Eigen::Vector3d extent = Eigen::Vector3d::Zero();    // larger horizontal, smaller horizontal, height
  Eigen::Vector4d orientation = Eigen::Vector4d(0, 0, 0, 1);
  std::vector<float> color_histogram;                  // hue × saturation, normalised; empty: unknown
  std::vector<ColorName> colors;
  std::optional<ShapeName> shape;
  float shape_confidence = 0;
  // Metres of doubt about the position from the camera pose (its declared
  // noise, or the scene registration's residual): widens the place gate.
  double position_uncertainty = 0;
  // The view is cut by the image border, or a nearer surface hides part of
  // it: its box is only a lower bound of the object's, so a smaller box
  // does not count against a match.
  bool truncated = false;
  bool occluded = false;
  bool cut() const { return truncated || occluded; }
  // Its highest points border the image's edge, a nearer surface or a
  // higher view at their depth (CutOf): its height (the top above the
  // support) is only a lower bound too.
  bool top_cut = false;
  // Measured points of the view (0: unknown). A box says little about a
  // piece of a surface; its share of the points says how much of the
  // object it is.
  std::size_t points = 0;
};

struct ResolverParams {
  // Weights of the per-annotation distances, each normalised to [0, 1].
  double position_weight = 0.4;
  double color_weight = 0.3;
  double size_weight = 0.2;
  double shape_weight = 0.1;
  // An object within this distance of its last position counts as in place;
  // the position distance is normalised by it.
  double position_gate = 0.12;
  // Relative size difference (mean over the three sides) that costs the full size distance.
  double size_scale = 0.75;
  // Appearance (colour, size, shape) distance above which two views are
  // never the same object; and the stricter one for an object seen away
  // from its last place, which is allowed only when that place was seen
  // empty this frame.
  double appearance_gate = 0.5;
  double moved_appearance_gate = 0.2;
  // A view taller than a remembered object (seen three times or more) by
  // more than this share of its height is not that object: nothing makes a
  // view of an object taller than it is. 0: off.
  double height_gate = 0.15;
  // A moved match also pays up to move_weight for the distance moved (full
  // at move_scale metres).
  double move_weight = 0.05;
  // Added to matching a gone object in its old place.
  double return_penalty = 0.25;
  double move_scale = 1.5;
  // Explicit costs of the alternatives to a match: the hypothesis is a new
  // object; the remembered object was not seen this frame. A match costing
  // more than their sum is never taken.
  double new_object_cost = 0.5;
  double not_seen_cost = 0.1;
  // Two remembered objects closer than this in appearance are look-alikes:
  // only their places tell them apart. An object without a look-alike that
  // was seen to leave keeps its identity wherever it reappears.
  double look_alike_gate = 0.3;
  // The appearance distance within which a distinctive object nobody saw
  // leave its place (out of view or hidden, not gone) keeps its identity
  // elsewhere. Off (0) by default: colour, box and shape cannot tell such
  // an object from a new one resembling it, which the benchmark showed as
  // wrong merges; the hypothesis names it as a candidate instead.
  double unseen_move_appearance_gate = 0;
  // The camera poses' uncertainty (one standard deviation per axis); the
  // place gate grows by three of them, the rotation's at the object's range.
  // Without poses they are the least doubt of the estimated pose.
  double pose_noise_mm = 5;
  double pose_noise_deg = 0.3;
  // Frames without a camera pose: estimate the camera's motion from the
  // objects against the remembered ones, and how far an agreeing object may
  // be from its remembered place.
  bool estimate_motion = true;
  double motion_inlier_distance = 0.05;
  int motion_min_objects = 2;
  // With estimate_motion: also measure the camera's motion between
  // consecutive frames from image features (ORB keypoints with their depth),
  // which carries the estimate over frames where too few objects agree.
  bool feature_motion = true;
  int feature_motion_keypoints = 500;
  // Late merges: a new identity seen this many times that looks like one
  // gone object never seen at the same time (and like no other such
  // object) is that object, come back where nobody expected it; and two
  // look-alike identities in one place are one object.
  bool fold_returned = true;
  int fold_min_sightings = 3;

  template <class V>
  void Serialize(V& v) {
    v.Param("position_weight", position_weight, "weight of the position distance").Range(0, 1);
    v.Param("color_weight", color_weight, "weight of the colour-histogram distance")
        .Range(0, 1);
    v.Param("size_weight", size_weight, "weight of the box-size distance").Range(0, 1);
    v.Param("shape_weight", shape_weight, "weight of the shape-class distance")
        .Range(0, 1);
    v.Param("position_gate", position_gate,
            "metres within which an object counts as in its place (and which normalises the position distance)")
        .Range(0.01, 5);
    v.Param("size_scale", size_scale,
            "mean relative side difference that costs the full size distance")
        .Range(0.01, 10);
    v.Param("appearance_gate", appearance_gate,
            "appearance distance above which two views are never one object")
        .Range(0, 1);
    v.Param("moved_appearance_gate", moved_appearance_gate,
            "appearance distance within which an object away from its place, whose place was seen empty, "
            "keeps its identity")
        .Range(0, 1);
    v.Param("height_gate", height_gate,
            "share by which a view may be taller than a remembered object whose top was seen twice or more and still be "
            "it (occlusion and the image border only shorten views); 0: off")
        .Range(0, 10);
    v.Param("move_weight", move_weight,
            "added to a moved match at move_scale metres and beyond (prefers short moves among look-alikes)")
        .Range(0, 1);
    v.Param("move_scale", move_scale, "metres of a move that cost the full move_weight")
        .Range(0.01, 100);
    v.Param("return_penalty", return_penalty,
            "added to matching a gone object in its old place")
        .Range(0, 10);
    v.Param("new_object_cost", new_object_cost,
            "cost of explaining a hypothesis as a new object")
        .Range(0, 10);
    v.Param("not_seen_cost", not_seen_cost,
            "cost of a remembered object not being seen this frame")
        .Range(0, 10);
    v.Param("look_alike_gate", look_alike_gate,
            "appearance distance under which two remembered objects are look-alikes that only position tells apart; "
            "an object without one that was seen to leave (gone) keeps its identity wherever it reappears")
        .Range(0, 1);
    v.Param("unseen_move_appearance_gate", unseen_move_appearance_gate,
            "appearance distance within which a distinctive object nobody saw leave its place keeps its identity "
            "elsewhere; 0: never, it is a new object naming the old one as a candidate (an object seen to leave, "
            "or gone, uses moved_appearance_gate)")
        .Range(0, 1);
    v.Param("pose_noise_mm", pose_noise_mm,
            "standard deviation of the camera position given with each frame, per axis, millimetres; without poses, the "
            "least doubt of the estimated position (the registration's residual when larger)")
        .Range(0, 1000);
    v.Param("pose_noise_deg", pose_noise_deg,
            "standard deviation of the camera orientation given with each frame, per axis, degrees; without poses, the "
            "doubt of the estimated orientation")
        .Range(0, 45);
    v.Param("estimate_motion", estimate_motion,
            "without camera poses, estimate the camera's motion from the objects against the remembered ones "
            "(else every frame is matched in the sensor frame)");
    v.Param("motion_inlier_distance", motion_inlier_distance,
            "metres within which a seen object agrees with its remembered place in the motion estimate")
        .Range(0.005, 1);
    v.Param("motion_min_objects", motion_min_objects,
            "seen objects that must agree with remembered places for a motion estimate")
        .Range(2, 100);
    v.Param("feature_motion", feature_motion,
            "with estimate_motion: also measure the camera's motion between consecutive frames from image features "
            "(ORB keypoints with depth), for frames where too few objects agree with remembered ones");
    v.Param("feature_motion_keypoints", feature_motion_keypoints, "ORB keypoints per frame for feature_motion")
        .Range(50, 5000);
    v.Param("fold_returned", fold_returned,
            "late merges: fold a new identity into the one gone object it looks like (within moved_appearance_gate) "
            "that was never seen at the same time, when no other object may be either of them; and two look-alike "
            "identities whose places a view of one of them covers into the older");
    v.Param("fold_min_sightings", fold_min_sightings,
            "sightings of the new identity before it is compared for a late merge (its averaged appearance)")
        .Range(1, 1000);
  }
};

// What the depth measurements say about an object's remembered place.
enum class PlaceView {
  kUnknown,   // out of view or no measurements there
  kOccupied,  // something is where the object was (or in front of it)
  kEmpty,     // the sensor sees through where the object was
};

// Looks at the remembered box (centre, extent and orientation as the
// belief holds them, x y z w) through the camera: samples points inside
// it, projects them into the organized cloud (the pinhole of `camera`) and
// compares the measured depth along each ray with the sample's depth.
// `slack`: metres of doubt about where the box projects (pose noise),
// added to the depth tolerance.
PlaceView CheckPlace(const PointCloud& cloud, const CameraIntrinsics& camera, const Eigen::Isometry3d& beliefs_to_camera,
                     const Eigen::Vector3d& position, const Eigen::Vector3d& extent, const Eigen::Vector4d& orientation,
                     double slack = 0);

// Whether the observation is in the belief's place: the same frame, within
// position_gate widened by the observation's position uncertainty.
bool WithinPlaceGate(const Observation& o, const ObjectBelief& b, const ResolverParams& params);

// Appearance (colour, size, shape) distance in [0, 1]; terms unknown on
// either side are left out of the weighted mean.
double AppearanceDistance(const Observation& o, const ObjectBelief& b, const ResolverParams& params);

// What this frame tells about one remembered object besides the
// observation: whether its place was seen, and whether it is the only
// remembered object the observation may be by appearance, the observation
// the only one looking like it (Resolve fills that in per pair).
struct BeliefContext {
  PlaceView place = PlaceView::kUnknown;
  bool distinctive = false;
  // Another remembered object, first seen after this one was last seen,
  // looks like it (Successors): this one may have moved there unseen.
  bool succeeded = false;
};

// A belief as a view of its object: its accumulated appearance and last
// place, to compare remembered objects with each other.
Observation ViewOf(const ObjectBelief& b);

// Per belief: the other remembered object, seen fold_min_sightings times
// and first seen only after this one was last seen, that looks most like
// it (within moved_appearance_gate); -1: none. That one may be this
// object, moved while nobody looked: a view in this one's place that is
// not even a look-alike of it (beyond look_alike_gate) is then not matched
// to it, and one that is, is matched with that doubt (a candidate).
std::vector<int> Successors(const std::vector<ObjectBelief>& beliefs, const ResolverParams& params);

// The cost of explaining observation `o` by belief `b` (kForbidden when
// gated out). In its place (within the gate, widened by the observation's
// position uncertainty) any belief may match; away from it only one that
// looks the same and whose place was seen empty, or one pushed aside (its
// place seen occupied and the observed box overlapping the remembered
// one), or one that left earlier (gone; or, with
// unseen_move_appearance_gate, one nobody saw leave) and is distinctive,
// its place not seen occupied.
double MatchCost(const Observation& o, const ObjectBelief& b, const BeliefContext& context, const ResolverParams& params);
// The same with their appearance distance already known.
double MatchCost(const Observation& o, const ObjectBelief& b, const BeliefContext& context, const ResolverParams& params,
                 double appearance);

// Whether the view cannot be the remembered object whatever its place: another
// frame, beyond appearance_gate, taller (height_gate), or not even a look-alike
// of an object that may have moved unseen to where its successor was first
// seen (BeliefContext::succeeded).
bool IsAnotherObject(const Observation& o, const ObjectBelief& b, const BeliefContext& context,
                     const ResolverParams& params, double appearance);

// Whether the circles inscribed in the view's and the remembered object's
// footprints overlap, beyond the view's position uncertainty: two objects
// cannot both stand there.
bool Overlaps(const Observation& o, const ObjectBelief& b);

// AppearanceDistance of every observation (rows) to every belief (columns):
// the frame's costliest part, computed once and shared.
Eigen::MatrixXd AppearanceMatrix(const std::vector<Observation>& observations, const std::vector<ObjectBelief>& beliefs,
                                 const ResolverParams& params);

// Match probability of a cost: 0.5 at the cost where matching and "new +
// not seen" are equal, towards 1 for a perfect match.
double MatchProbability(double cost, const ResolverParams& params);

struct Candidate {
  int belief = -1;
  double probability = 0;
};

struct Resolution {
  std::vector<int> belief_of;        // per observation: index into beliefs, or -1 for a new object
  std::vector<double> probability;   // per observation: match probability (new: 1 - the best rejected one's)
  // Per observation: the remembered objects it may be, most probable first,
  // when that is ambiguous (look-alikes away from their places, or a close
  // second match); empty otherwise.
  std::vector<std::vector<Candidate>> candidates;
  // Per belief: not seen, and a view that is another object (IsAnotherObject)
  // overlaps its place (Overlaps): it is no longer there, as if its place
  // were seen empty.
  std::vector<bool> displaced;
};

// Per observation and belief: whether appearance alone may tell that the
// observation, away from the belief's place, is that object. It is when
// the belief is the only remembered object it may be (no other within
// look_alike_gate, leaving out those another observation shows in their
// places), or the only one of its look-alikes seen to leave its place
// (gone, or its place seen empty now); and no other observation away from
// every place looks like the belief, and the observation does not stand in
// the place of another remembered object it may be (then it may be that
// one, or a piece of it, even when another view shows that one too).
std::vector<std::vector<bool>> Distinctive(const std::vector<Observation>& observations,
                                           const std::vector<ObjectBelief>& beliefs, const std::vector<PlaceView>& places,
                                           const ResolverParams& params, const Eigen::MatrixXd& appearance);

// One global assignment for the frame (Hungarian method over the match
// costs, with a "new object" alternative per observation and a "not seen"
// alternative per belief); never greedy, never two observations to one
// object. `places`: per belief, what the depth data showed of its place;
// `appearance`: their AppearanceMatrix when the caller has it.
Resolution Resolve(const std::vector<Observation>& observations, const std::vector<ObjectBelief>& beliefs,
                   const std::vector<PlaceView>& places, const ResolverParams& params,
                   const Eigen::MatrixXd* appearance = nullptr);

// Whether `piece`, left over by the assignment, is a part of the object
// `whole` (matched to belief `b` in the same frame) shows: its box lies
// within b's footprint beside `whole`, no side longer than b's (no
// horizontal side, when whole's top is cut: the object may rise into the
// piece), and its colours are b's.
bool IsFragmentOf(const Observation& piece, const Observation& whole, const ObjectBelief& b);

// Per observation: the belief whose object another observation shows in
// its place and of which this one is a piece beside it (IsFragmentOf,
// under half the object's volume; the other view may be a piece too);
// -1 for none. Such a piece is
// never matched to a remembered object away from its place: a sliver of
// an over-segmented view is no evidence that a look-alike moved there.
std::vector<int> PiecesBesideTheirObjects(const std::vector<Observation>& observations,
                                          const std::vector<ObjectBelief>& beliefs, const ResolverParams& params,
                                          const Eigen::MatrixXd& appearance);

// Per observation: of the beliefs whose object another observation shows
// in its place and of which this one may be a piece (IsFragmentOf, with
// under half the points of that other view; a box says little about a
// piece of a surface), the nearest to it; -1 for none. Such a view is
// never matched to a belief farther from it than that one: a piece of an
// over-segmented view within a look-alike's place gate took the
// look-alike's identity.
std::vector<int> NearestObjectBeside(const std::vector<Observation>& observations,
                                     const std::vector<ObjectBelief>& beliefs, const ResolverParams& params,
                                     const Eigen::MatrixXd& appearance);

// Folds `later`, a newer identity of the same object, into `belief`: the
// sightings of both (sizes, colours and shape votes weighed by them), the
// first sighting of either, and the place, state and last sighting of the
// one seen last.
void Fold(ObjectBelief& belief, const ObjectBelief& later);

// Folds a sighting into a belief: position and pose replaced, size and
// colour histogram averaged, shape voted, times and frames recorded.
void Observe(ObjectBelief& belief, const Observation& o, std::int64_t stamp_ns, std::int64_t frame_index,
             const std::string& frame_id);

}  // namespace percas::annotators::identity
