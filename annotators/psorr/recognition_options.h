#pragma once

#include <cstdint>

#include "primitive_decomposition.h"

namespace percas::annotators::psorr {

// The quantisation of the point-pair feature f(u, v) = (‖pv − pu‖,
// ∠(nu, nv), ∠(nu, pv − pu), ∠(nv, pu − pv)) that keys the hash table.
struct PairFeatureOptions {
  double distance_step = 0.01;   // metres per bin
  double angle_step_deg = 10;    // degrees per bin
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

}  // namespace percas::annotators::psorr
