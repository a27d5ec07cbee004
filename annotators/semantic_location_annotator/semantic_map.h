#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace percas::annotators {

// A named region of the world: a box, yawed about world z.
struct SemanticRegion {
  std::string name;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  double yaw = 0;  // radians about world z

  bool Contains(const Eigen::Vector3d& world_point, double margin) const;
};

// The robot's semantic map: named boxes in the world frame (docs/annotators.md
// gives the file format).
struct SemanticMap {
  std::vector<SemanticRegion> regions;

  // The smallest region containing the point (grown by `margin` metres on
  // every side), or nullptr: a cup on a tray on a table is "tray".
  const SemanticRegion* Locate(const Eigen::Vector3d& world_point, double margin = 0) const;
};

// Reads a semantic map YAML file strictly: unknown keys, missing keys and
// non-positive sizes are ConfigErrors naming file:line:column and the key.
SemanticMap LoadSemanticMap(const std::string& path);
SemanticMap ParseSemanticMap(const std::string& yaml_text, const std::string& origin);

}  // namespace percas::annotators
