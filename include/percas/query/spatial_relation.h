#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>

#include "percas/memory/object_query.h"

namespace percas {

struct SemanticRegion;

// A relation a detect query asks between the answer and something else: a
// remembered object (on, next_to, left_of, right_of) or a region of the
// semantic map (inside). docs/queries.md gives the geometry.
struct SpatialRelation {
  enum class Kind { kOn, kNextTo, kLeftOf, kRightOf, kInside };
  Kind kind = Kind::kNextTo;
  std::string
      target; // an object's identity, or a region's name (inside; on a region)
  // Where left and right are seen from (left_of, right_of): a point in the
  // objects' frame; unset, the sensor's origin (objects in the sensor frame
  // only).
  std::optional<Eigen::Vector3d> viewer;
};

const char *RelationName(SpatialRelation::Kind kind);

// The geometry, on last poses (ObjectPose): plain functions the query
// answer, the Prolog rules' test and users share.
namespace spatial {

// Centres at most this far apart are next to each other (metres).
inline constexpr double kNextToDistance = 0.3;
// A box rests on another when its bottom is within this of the other's top.
inline constexpr double kSupportGap = 0.04;
// Left or right: at least this far beside the line of sight (metres), so
// that objects in line are neither.
inline constexpr double kBesideMargin = 0.02;

// The frame's up direction: world +z, the sensor's -y (camera y points down).
Eigen::Vector3d Up(const ObjectPose &pose);

// Both poses known and in one frame.
bool Comparable(const ObjectPose &a, const ObjectPose &b);

double Distance(const ObjectPose &a, const ObjectPose &b);

bool NextTo(const ObjectPose &a, const ObjectPose &b);

// `above` rests on `below`: its bottom at `below`'s top (within
// kSupportGap) and its centre over `below`'s footprint (a disc of half the
// larger side). Needs both extents.
bool On(const ObjectPose &above, const ObjectPose &below);

// How far `a` is to the left of `b` as seen from `viewer`, across the
// horizontal line of sight to `b` (negative: to the right).
double LeftOffset(const ObjectPose &a, const ObjectPose &b,
                  const Eigen::Vector3d &viewer);

// `a` left (right) of `b` as the viewer sees them: in one frame, `a` in
// front of the viewer, and more than kBesideMargin beside the line of sight.
bool LeftOf(const ObjectPose &a, const ObjectPose &b,
            const Eigen::Vector3d &viewer);
bool RightOf(const ObjectPose &a, const ObjectPose &b,
             const Eigen::Vector3d &viewer);

// The centre inside the region (world frame only).
bool Inside(const ObjectPose &a, const SemanticRegion &region);

} // namespace spatial
} // namespace percas
