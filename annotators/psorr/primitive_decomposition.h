#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <utility>
#include <vector>

#include "oriented_box.h"

namespace percas::annotators::psorr {

enum class PrimitiveKind { kPlane, kCylinder };

// The model of a primitive: a plane n·x + d = 0 (n towards the points'
// normals), or a cylinder by a point on its axis, the unit axis and radius.
struct PrimitiveModel {
  PrimitiveKind kind = PrimitiveKind::kPlane;
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double d = 0;
  Eigen::Vector3d axis_point = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  double radius = 0;
};

// One primitive of a decomposition (PSORR, Somani et al.): its model, the
// points it explains and its (approximately) minimum-volume bounding box.
struct Primitive : PrimitiveModel {
  std::vector<int> inliers;  // indices into the decomposed points
  OrientedBox3 box;
  double fitness = 0;        // inliers / points − K · parameters
};

// The primitive shape graph: primitives as nodes, adjacency (inliers closer
// than DecomposeOptions::adjacency_distance) as edges (i < j).
struct PrimitiveGraph {
  std::vector<Primitive> primitives;
  std::vector<std::pair<int, int>> adjacency;
};

struct DecomposeOptions {
  double distance = 0.004;                 // metres from the model for an inlier
  double max_normal_deviation_deg = 20;    // between a point's normal and the model's
  int min_inliers = 40;
  int candidates_per_round = 120;          // random minimal samples per extracted primitive
  // K: the description-length weight of a parameter (a plane has 4, a
  // cylinder 7), in units of the fraction of points explained.
  double description_weight = 0.002;
  double cluster_distance = 0.012;         // a primitive's inliers are one connected patch at this spacing
  double adjacency_distance = 0.012;
  double min_radius = 0.01, max_radius = 0.25;
  bool cylinders = true;
  bool merge = true;                       // MDL merging of primitive pairs
  std::uint64_t seed = 1;
};

// The points of `idx` in groups linked by steps of at most `spacing`, each
// group's indices sorted.
std::vector<std::vector<int>> ConnectedComponents(const std::vector<int>& idx, const std::vector<Eigen::Vector3d>& points,
                                                  double spacing);

// Decomposes oriented points (normals unit length) into planes and
// cylinders: candidates from random minimal samples (one oriented point
// for a plane, two for a cylinder), every remaining point tested against
// the best; the largest connected patch of its inliers becomes a primitive
// and leaves the pool. Then pairs of primitives of one kind are merged,
// greedily by gain, while one model describes them more briefly (MDL).
PrimitiveGraph Decompose(const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals,
                         const DecomposeOptions& options = {});

}  // namespace percas::annotators::psorr
