#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "percas/memory/object_attribute.h"
#include "percas/types/feature_visitor.h"

namespace percas {

struct StoredObject;

// A remembered object's box pose at its last sighting: world coordinates
// when the camera pose was known, else the sensor's.
struct ObjectPose {
  std::string frame;  // "world", "sensor", or empty when unknown
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector4d orientation = Eigen::Vector4d(0, 0, 0, 1);  // qx, qy, qz, qw
  // The box's sides: the larger horizontal, the smaller, the height (along
  // world z, or the sensor's -y); zeros when not known (objects stored
  // before extents were).
  Eigen::Vector3d extent = Eigen::Vector3d::Zero();

  void Serialize(FeatureVisitor& v) {
    v("frame", frame, "world or sensor; empty when unknown");
    v("position", position, "box centre, metres");
    v("orientation", orientation, "box axes as a unit quaternion qx, qy, qz, qw");
    v("extent", extent, "box sides: the larger horizontal, the smaller, the height, metres; zeros when unknown");
  }
};

// One evidence of a query: a symbolic attribute equal (or not) to a value,
// or a numeric one compared with a number.
struct AttributeConstraint {
  enum class Op { kEq, kNe, kLt, kLe, kGt, kGe };
  std::string key;
  Op op = Op::kEq;
  std::string value;  // symbolic constraints
  double number = 0;  // numeric ones

  bool numeric() const noexcept { return value.empty(); }
  // Whether one attribute value satisfies it (same key assumed).
  bool Holds(const std::string& symbol, double x) const noexcept;
};

// What `detect` asks of the memory: every evidence (or, partial, any), in
// one of the states (empty: any), last seen within [seen_after,
// seen_before].
struct ObjectQuery {
  std::vector<AttributeConstraint> where;
  std::vector<std::string> states{"present"};
  std::int64_t seen_after_ns = std::numeric_limits<std::int64_t>::min();
  std::int64_t seen_before_ns = std::numeric_limits<std::int64_t>::max();
  bool partial = false;   // objects matching some evidence, ranked by how many
  std::size_t limit = 0;   // 0: all
  std::size_t offset = 0;  // ranked matches skipped before the limit (paging)
};

struct ObjectMatch {
  std::string id;
  std::string state;
  std::int64_t first_seen_ns = 0;
  std::int64_t last_seen_ns = 0;
  ObjectPose pose;
  std::vector<ObjectAttribute> attributes;  // all of the object's, with provenance
  int matched = 0;    // evidences satisfied
  double score = 0;   // matched evidences' confidences summed: the rank after `matched`
};

struct ObjectQueryResult {
  std::vector<ObjectMatch> objects;
  // Remembered objects whose attributes were loaded and compared: the
  // index's candidates, not the memory's size.
  std::int64_t examined = 0;
};

// The reference answer: `query` over `objects`, ranked by evidences
// matched, then score, then most recently seen, then id. Stores that push
// queries down give the same answer.
ObjectQueryResult MatchObjects(const std::vector<StoredObject>& objects, const ObjectQuery& query);
// The same, moving the matches' values out of `objects`.
ObjectQueryResult MatchObjects(std::vector<StoredObject>&& objects, const ObjectQuery& query);
// That order, for stores that collect matches themselves.
void RankMatches(std::vector<ObjectMatch>& matches);
// The page of ranked matches a query's offset and limit (0: all) ask for.
void KeepPage(std::vector<ObjectMatch>& ranked, std::size_t offset, std::size_t limit);

// What a store's indexes can narrow a query by: its evidences that an
// index answers (a symbol's equality, a number's comparison; "not red"
// needs every value of an object), or none when an index cannot bound
// the answer (no such evidence, or a partial query with an evidence the
// index does not answer). The reference matcher checks the rest.
std::vector<const AttributeConstraint*> IndexedEvidences(const ObjectQuery& query);

// The names of the states an object can be in (percas.ObjectBelief.state).
const std::vector<std::string>& ObjectStateNames();

}  // namespace percas
