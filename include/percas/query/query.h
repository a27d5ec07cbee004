#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "percas/memory/object_query.h"
#include "percas/query/attribute_catalogue.h"
#include "percas/query/spatial_relation.h"

namespace percas {

class PerceptualMemory;
struct SemanticMap;

// A perception query (docs/queries.md): `detect` objects by description
// from memory. One value, three front ends: JSON (ParseJsonQuery), this
// builder for executives that link the library, and (later) Prolog.
//
//   const Query q = Query::Detect().Where("color", "red").Where("shape", "cylinder");
//   const ObjectQueryResult r = memory->FindObjects(q.Validated(catalogue).detect());
class Query {
 public:
  static Query Detect();

  Query& Where(std::string key, std::string value);          // key = value
  Query& WhereNot(std::string key, std::string value);       // no value of key is value
  Query& Where(std::string key, std::string op, double number);  // op: = != < <= > >=
  Query& InState(std::string state);  // present (default), occluded, gone or any
  Query& SeenAfter(std::int64_t ns);
  Query& SeenBefore(std::int64_t ns);
  Query& Partial(bool partial = true);
  Query& Limit(std::size_t limit);
  Query& Offset(std::size_t offset);  // the ranked matches skipped first (paging)
  // Spatial relations (every one must hold, partial or not): on a
  // remembered object or a location, next to / left of / right of an
  // object, inside a region of the semantic map.
  Query& On(std::string object_or_location);
  Query& NextTo(std::string object);
  Query& LeftOf(std::string object, std::optional<Eigen::Vector3d> viewer = std::nullopt);
  Query& RightOf(std::string object, std::optional<Eigen::Vector3d> viewer = std::nullopt);
  Query& Inside(std::string region);

  const ObjectQuery& detect() const noexcept { return detect_; }
  const std::vector<SpatialRelation>& relations() const noexcept { return relations_; }
  // Checks every key and value against what the annotators declare; throws
  // ConfigError naming the unknown key (listing the known ones) or value
  // (listing the domain). Returns *this for chaining.
  const Query& Validated(const AttributeCatalogue& catalogue) const;

 private:
  Query& Relate(SpatialRelation::Kind kind, std::string target, std::optional<Eigen::Vector3d> viewer);

  ObjectQuery detect_;
  std::vector<SpatialRelation> relations_;
  bool states_set_ = false;
};

// The query's answer from `memory`: its evidences pushed down to the store
// (FindObjects), then its relations checked against the objects they name
// (FindObject) or the map's regions (`map`, needed by inside). "on" a name
// that is no remembered object is the location evidence. Throws ConfigError
// naming a relation's unknown object or region, an inside without a map, or
// left/right in the world frame without a viewer.
ObjectQueryResult AnswerQuery(const Query& query, const PerceptualMemory& memory, const SemanticMap* map = nullptr);

// {"detect": {"color": "red", "volume_l": {"<": 0.5}, "state": "any",
//  "seen_after": NS, "match": "partial", "limit": 10, "next_to": "obj-...",
//  "left_of": {"object": "obj-...", "from": [x, y, z]}, "inside": "counter"}}.
// Throws ConfigError
// naming what is malformed ("query: detect.volume_l: ...").
Query ParseJsonQuery(const std::string& text);

struct QueryPlan;

// The answer as one JSON document: {"objects": [...], "examined": N}; each
// object carries identity, state, pose, first/last seen, its attributes by
// key (with the same field names as `percas run`'s objects) and, under
// "provenance", where each value came from and how old it is at `now_ns`.
// With `plan` (what a live look would take), also "plan": [{"annotator",
// "reason"}, ...].
std::string AnswerJson(const ObjectQueryResult& result, const AttributeCatalogue& catalogue, std::int64_t now_ns,
                       const QueryPlan* plan = nullptr);

}  // namespace percas
