#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "model_library.h"
#include "primitive_decomposition.h"
#include "sensor_view.h"

namespace percas::annotators::psorr {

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
// With `scene_points` (the points `scene` was decomposed from), a winner
// must also lie on the model's surface (min_point_share); with `view` (all
// of the frame, sensor coordinates), it must leave free what the sensor saw
// through (max_free_space_share): a block seen from its plain side is not
// the pose that would put its boss in front of it.
std::vector<Recognition> Recognize(const PrimitiveGraph& scene, const ModelLibrary& library,
                                   RecognitionStats* stats = nullptr, const std::vector<Eigen::Vector3d>* scene_points = nullptr,
                                   const SensorView* view = nullptr);

}  // namespace percas::annotators::psorr
