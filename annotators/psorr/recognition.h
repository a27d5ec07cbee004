#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "point_grid.h"
#include "primitive_decomposition.h"

namespace percas::annotators::psorr {

// The quantisation of the point-pair feature f(u, v) = (‖pv − pu‖,
// ∠(nu, nv), ∠(nu, pv − pu), ∠(nv, pu − pv)) that keys the hash table.
struct PairFeatureOptions {
  double distance_step = 0.01;   // metres per bin
  double angle_step_deg = 10;    // degrees per bin
};

// A model: its decomposition (in model coordinates) and its name.
struct ModelEntry {
  std::string name;
  PrimitiveGraph graph;
  double primitives_volume = 0;  // sum of the primitives' box volumes
  std::shared_ptr<const PointGrid> surface;  // the model's points, for the final checks
  std::vector<Eigen::Vector3d> points, normals;
};

struct ModelPair {
  int model = 0;
  int first = 0, second = 0;  // the model's primitives the two points lie on
  Eigen::Isometry3d frame = Eigen::Isometry3d::Identity();  // F_uv: pair frame to model coordinates
};

struct RecognitionOptions {
  PairFeatureOptions feature;
  DecomposeOptions decompose;
  int pairs_per_primitive_pair = 400;   // sampled model point pairs for each pair of distinct primitives
  double box_thickness = 0.01;          // planes' boxes are at least this thick for verification
  // Intersection volume / model primitives' volume: at most the visible
  // share of the model's surface, about 1/3 for a box seen from one side.
  double min_score = 0.1;
  // The scene primitives' covered share, each weighted by its inliers: how
  // much of what is seen the model explains. A hypothesis segment that the model covers
  // only in part (a larger look-alike box, another object) is rejected.
  double min_scene_share = 0.5;
  // A visible face is no larger than the model face it shows: the scene
  // plane's in-plane extents may exceed the model plane's by this share
  // plus extent_margin (noise, the cells' size).
  double extent_tolerance = 0.15;
  double extent_margin = 0.012;
  // A cylinder with no plane at an angle to its axis leaves the turn about
  // the axis free: tried in this many steps.
  int cylinder_turns = 8;
  // The final check, when the scene's points are given: the share of them
  // within point_distance of the model's surface, at the pose.
  double min_point_share = 0.6;
  double point_distance = 0.006;
  // And free space: model points facing the sensor (at the origin) must not
  // lie more than free_space_margin in front of what the sensor measured
  // along their ray; at most this share of them may.
  double max_free_space_share = 0.1;
  double free_space_margin = 0.015;
  int refined_hypotheses = 20;          // best hypotheses refined on all their matched planes and verified again
  std::uint64_t seed = 7;

  template <class V>
  void Serialize(V& v) {
    v.Param("distance", decompose.distance, "inlier distance of a primitive, metres").Range(0.0005, 0.05);
    v.Param("min_score", min_score, "verification score a recognition needs").Range(0, 1);
  }
};

// A model library: models and the hash table of their oriented point
// pairs. Model pairs are sampled from points of every pair of distinct
// model planes, so that any two visible faces of a partial view find them.
class ModelLibrary {
 public:
  explicit ModelLibrary(RecognitionOptions options = {}) : options_(std::move(options)) {}

  // Decomposes a model given as oriented points (model coordinates) and adds
  // its pairs to the table; returns the model's index.
  int Add(const std::string& name, const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals);

  const std::vector<ModelEntry>& models() const noexcept { return models_; }
  std::size_t pair_count() const noexcept { return pairs_; }
  const RecognitionOptions& options() const noexcept { return options_; }
  const std::vector<ModelPair>* Find(std::uint64_t key) const;

 private:
  RecognitionOptions options_;
  std::vector<ModelEntry> models_;
  std::unordered_map<std::uint64_t, std::vector<ModelPair>> table_;
  std::size_t pairs_ = 0;
};

// The hash key of an oriented point pair (0 when the pair has no stable frame).
std::uint64_t PairKey(const Eigen::Vector3d& pu, const Eigen::Vector3d& nu, const Eigen::Vector3d& pv,
                      const Eigen::Vector3d& nv, const PairFeatureOptions& options);
// F_uv: origin pu, x along nu, y towards pv across nu.
Eigen::Isometry3d PairFrame(const Eigen::Vector3d& pu, const Eigen::Vector3d& nu, const Eigen::Vector3d& pv);

struct Recognition {
  int model = -1;
  std::string name;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // model coordinates to scene coordinates
  double score = 0;                                         // intersection volume / model primitives' volume
  double scene_share = 0;                                   // share of the scene primitives (by inliers) covered
};

struct RecognitionStats {
  std::size_t matches = 0;         // model pairs found in the hash table's bins
  std::size_t hypotheses = 0;      // poses verified: one per scene plane pair and model plane pair, and the cylinders'
  std::size_t cylinder_hypotheses = 0;  // of them, from cylinders
  double verify_seconds = 0;       // time spent verifying them
};

// Recognises library models in a decomposed scene (one object's segment,
// or a scene of objects apart): every ordered pair of scene planes
// (centroid + normal) is looked up in the hash table and its neighbouring
// bins. The matches of one model plane pair all align the same two planes,
// so they make one hypothesis: the pose that fits the two model planes onto
// the two scene planes (normals, offsets, centred along their common edge),
// kept only when both scene faces fit within their model faces. Scene
// cylinders add hypotheses of their own: on each model cylinder of their
// radius, with a plane pair fixing what the axis leaves free. Each is
// verified by intersecting the model primitives' boxes, moved by the pose,
// with the scene primitives' boxes; the best are refined on every plane
// they match and verified again. The hypotheses explaining the most of
// both model and scene (min_score, min_scene_share), apart from each
// other, win.
// What the sensor (at the origin) measured along each ray: the nearest
// depth per bin of viewing direction (x/z, y/z in steps of `step`, about
// 2 pixels of a VGA Kinect). Built once per frame from all its points.
class SensorView {
 public:
  explicit SensorView(const std::vector<Eigen::Vector3d>& points, double step = 0.004);
  // A cloud's positions as they are (NaN where nothing was measured).
  explicit SensorView(const std::vector<Eigen::Vector3f>& points, double step = 0.004);
  // The nearest depth measured around p's ray (its bin and the 8 next to
  // it); 0 where nothing was measured.
  double Nearest(const Eigen::Vector3d& p) const;

 private:
  template <class Points>
  void Build(const Points& points);
  std::size_t Index(const Eigen::Vector3d& p) const;
  double step_;
  double u0_ = 0, v0_ = 0;
  int width_ = 0, height_ = 0;
  std::vector<float> nearest_;
};

// With `scene_points` (the points `scene` was decomposed from), a winner
// must also lie on the model's surface (min_point_share); with `view` (all
// of the frame, sensor coordinates), it must leave free what the sensor saw
// through (max_free_space_share): a block seen from its plain side is not
// the pose that would put its boss in front of it.
std::vector<Recognition> Recognize(const PrimitiveGraph& scene, const ModelLibrary& library,
                                   RecognitionStats* stats = nullptr, const std::vector<Eigen::Vector3d>* scene_points = nullptr,
                                   const SensorView* view = nullptr);

}  // namespace percas::annotators::psorr
