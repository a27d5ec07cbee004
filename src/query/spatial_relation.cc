#include "percas/query/spatial_relation.h"

#include <Eigen/Geometry>
#include <cmath>

#include "percas/world/semantic_map.h"

namespace percas {

const char *RelationName(SpatialRelation::Kind kind) {
  switch (kind) {
  case SpatialRelation::Kind::kOn:
    return "on";
  case SpatialRelation::Kind::kNextTo:
    return "next_to";
  case SpatialRelation::Kind::kLeftOf:
    return "left_of";
  case SpatialRelation::Kind::kRightOf:
    return "right_of";
  case SpatialRelation::Kind::kInside:
    return "inside";
  }
  return "?";
}

namespace spatial {

Eigen::Vector3d Up(const ObjectPose &pose) {
  return pose.frame == "sensor" ? Eigen::Vector3d(0, -1, 0)
                                : Eigen::Vector3d(0, 0, 1);
}

bool Comparable(const ObjectPose &a, const ObjectPose &b) {
  return !a.frame.empty() && a.frame == b.frame;
}

double Distance(const ObjectPose &a, const ObjectPose &b) {
  return (a.position - b.position).norm();
}

bool NextTo(const ObjectPose &a, const ObjectPose &b) {
  return Comparable(a, b) && Distance(a, b) <= kNextToDistance;
}

bool On(const ObjectPose &above, const ObjectPose &below) {
  if (!Comparable(above, below) || above.extent.z() <= 0 ||
      below.extent.z() <= 0)
    return false;
  const Eigen::Vector3d up = Up(below);
  const double bottom = above.position.dot(up) - above.extent.z() / 2;
  const double top = below.position.dot(up) + below.extent.z() / 2;
  const Eigen::Vector3d d = above.position - below.position;
  const double horizontal = (d - d.dot(up) * up).norm();
  return std::abs(bottom - top) <= kSupportGap &&
         horizontal <= below.extent.x() / 2;
}

double LeftOffset(const ObjectPose &a, const ObjectPose &b,
                  const Eigen::Vector3d &viewer) {
  const Eigen::Vector3d up = Up(b);
  Eigen::Vector3d sight = b.position - viewer;
  sight -= sight.dot(up) * up;
  const double length = sight.norm();
  if (length < 1e-9)
    return 0; // the viewer above b: no left or right
  return sight.cross(a.position - b.position).dot(up) / length;
}

namespace {

// Whether `a` is in front of the viewer looking towards `b` (horizontally).
bool Ahead(const ObjectPose &a, const ObjectPose &b,
           const Eigen::Vector3d &viewer) {
  const Eigen::Vector3d up = Up(b);
  Eigen::Vector3d sight = b.position - viewer;
  sight -= sight.dot(up) * up;
  return (a.position - viewer).dot(sight) > 0;
}

} // namespace

bool LeftOf(const ObjectPose &a, const ObjectPose &b,
            const Eigen::Vector3d &viewer) {
  return Comparable(a, b) && Ahead(a, b, viewer) &&
         LeftOffset(a, b, viewer) > kBesideMargin;
}

bool RightOf(const ObjectPose &a, const ObjectPose &b,
             const Eigen::Vector3d &viewer) {
  return Comparable(a, b) && Ahead(a, b, viewer) &&
         LeftOffset(a, b, viewer) < -kBesideMargin;
}

bool Inside(const ObjectPose &a, const SemanticRegion &region) {
  return a.frame == "world" && region.Contains(a.position, 0);
}

} // namespace spatial
} // namespace percas
