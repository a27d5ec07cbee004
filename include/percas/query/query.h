#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "percas/memory/object_query.h"
#include "percas/query/attribute_catalogue.h"

namespace percas {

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

  const ObjectQuery& detect() const noexcept { return detect_; }
  // Checks every key and value against what the annotators declare; throws
  // ConfigError naming the unknown key (listing the known ones) or value
  // (listing the domain). Returns *this for chaining.
  const Query& Validated(const AttributeCatalogue& catalogue) const;

 private:
  ObjectQuery detect_;
  bool states_set_ = false;
};

// {"detect": {"color": "red", "volume_l": {"<": 0.5}, "state": "any",
//  "seen_after": NS, "match": "partial", "limit": 10}}. Throws ConfigError
// naming what is malformed ("query: detect.volume_l: ...").
Query ParseJsonQuery(const std::string& text);

// The answer as one JSON document: {"objects": [...], "examined": N}; each
// object carries identity, state, pose, first/last seen, its attributes by
// key (with the same field names as `percas run`'s objects) and, under
// "provenance", where each value came from and how old it is at `now_ns`.
std::string AnswerJson(const ObjectQueryResult& result, const AttributeCatalogue& catalogue, std::int64_t now_ns);

}  // namespace percas
