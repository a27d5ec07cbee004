#pragma once

#include <Eigen/Geometry>
#include <string>
#include <utility>
#include <vector>

namespace percas {

// A named region of the world: a box, yawed about world z.
struct SemanticRegion {
  std::string name;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  double yaw = 0; // radians about world z

  bool Contains(const Eigen::Vector3d &world_point, double margin) const;
};

// An object the map expects in one of its regions, described by attribute
// values as a detect query describes it (docs/queries.md, expectations).
struct ExpectedObject {
  std::string name;   // for the report: the `name` key, else "expected[i]"
  std::string region; // one of the map's regions
  std::vector<std::pair<std::string, std::string>>
      where; // attribute = value, in file order
  std::string
      origin; // file:line:column, for what is checked later (the attributes)
};

// The robot's semantic map: named boxes in the world frame and the objects
// expected in them (docs/annotators.md gives the file format).
struct SemanticMap {
  std::vector<SemanticRegion> regions;
  std::vector<ExpectedObject> expected;

  const SemanticRegion *Find(const std::string &name) const;

  // The smallest region containing the point (grown by `margin` metres on
  // every side), or nullptr: a cup on a tray on a table is "tray".
  const SemanticRegion *Locate(const Eigen::Vector3d &world_point,
                               double margin = 0) const;
};

// Reads a semantic map YAML file strictly: unknown keys, missing keys,
// non-positive sizes and expected objects in unknown regions are
// ConfigErrors naming file:line:column and the key.
SemanticMap LoadSemanticMap(const std::string &path);
SemanticMap ParseSemanticMap(const std::string &yaml_text,
                             const std::string &origin);

} // namespace percas
