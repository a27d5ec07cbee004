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
  }
};

// What the depth measurements say about an object's remembered place.
enum class PlaceView {
  kUnknown,   // out of view or no measurements there
  kOccupied,  // something is where the object was (or in front of it)
  kEmpty,     // the sensor sees through where the object was
};

// Looks at the remembered box through the camera: samples points inside
// it, projects them into the organized cloud (the pinhole of `camera`) and
// compares the measured depth along each ray with the sample's depth.
PlaceView CheckPlace(const PointCloud& cloud, const CameraIntrinsics& camera, const Eigen::Isometry3d& beliefs_to_camera,
                     const Eigen::Vector3d& position, const Eigen::Vector3d& extent);

// The pinhole of an organized cloud from its own points (least squares of
// pixel coordinates on x/z and y/z), for sources without intrinsics.
std::optional<CameraIntrinsics> EstimateIntrinsics(const PointCloud& cloud);

// Appearance (colour, size, shape) distance in [0, 1]; terms unknown on
// either side are left out of the weighted mean.
double AppearanceDistance(const Observation& o, const ObjectBelief& b, const ResolverParams& params);

// The cost of explaining observation `o` by belief `b` (kForbidden when
// gated out); `place_empty`: b's place was seen empty this frame.
double MatchCost(const Observation& o, const ObjectBelief& b, bool place_empty, const ResolverParams& params);

// Match probability of a cost: 0.5 at the cost where matching and "new +
// not seen" are equal, towards 1 for a perfect match.
double MatchProbability(double cost, const ResolverParams& params);

struct Resolution {
  std::vector<int> belief_of;        // per observation: index into beliefs, or -1 for a new object
  std::vector<double> probability;   // per observation: match probability (new: 1 - the best rejected one's)
};

// One global assignment for the frame (Hungarian method over the match
// costs, with a "new object" alternative per observation and a "not seen"
// alternative per belief); never greedy, never two observations to one object.
Resolution Resolve(const std::vector<Observation>& observations, const std::vector<ObjectBelief>& beliefs,
                   const std::vector<bool>& place_empty, const ResolverParams& params);

// Folds a sighting into a belief: position and pose replaced, size and
// colour histogram averaged, shape voted, times and frames recorded.
void Observe(ObjectBelief& belief, const Observation& o, std::int64_t stamp_ns, std::int64_t frame_index,
             const std::string& frame_id);

}  // namespace percas::annotators::identity
