#include "percas/query/query.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>

#include "percas/error.h"
#include "query/answer_json.h"
#include "percas/memory/perceptual_memory.h"
#include "percas/query/query_plan.h"
#include "percas/world/semantic_map.h"

namespace percas {
namespace {

using json = nlohmann::ordered_json;
using Op = AttributeConstraint::Op;

Op ParseOp(const std::string& op, const std::string& where) {
  static const std::map<std::string, Op> kOps = {{"=", Op::kEq}, {"==", Op::kEq}, {"!=", Op::kNe},
                                                 {"<", Op::kLt}, {"<=", Op::kLe}, {">", Op::kGt},
                                                 {">=", Op::kGe}};
  const auto it = kOps.find(op);
  if (it == kOps.end()) throw ConfigError(where + ": operator '" + op + "' (expected =, !=, <, <=, > or >=)");
  return it->second;
}

std::string Join(const std::vector<std::string>& values) {
  std::string out;
  for (const auto& v : values) out += (out.empty() ? "" : ", ") + v;
  return out;
}

std::int64_t ReadNs(const json& value, const std::string& where) {
  if (!value.is_number_integer()) throw ConfigError(where + ": expected ns since the epoch (an integer)");
  return value.get<std::int64_t>();
}

// Queries nest two or three levels; nlohmann's parser recurses per level,
// so a hostile query of a million '[' would exhaust the stack first.
constexpr int kMaxQueryDepth = 32;

void CheckDepth(const std::string& text) {
  int depth = 0;
  bool in_string = false, escaped = false;
  for (const char c : text) {
    if (in_string) {
      if (escaped) {
        escaped = false;
      } else if (c == '\\') {
        escaped = true;
      } else if (c == '"') {
        in_string = false;
      }
      continue;
    }
    if (c == '"') in_string = true;
    if (c == '{' || c == '[') ++depth;
    if (c == '}' || c == ']') --depth;
    if (depth > kMaxQueryDepth) {
      throw ConfigError("query: nested deeper than " + std::to_string(kMaxQueryDepth) + " levels");
    }
  }
}

}  // namespace

Query Query::Detect() { return Query(); }

Query& Query::Where(std::string key, std::string value) {
  AttributeConstraint c;
  c.key = std::move(key);
  c.value = std::move(value);
  detect_.where.push_back(std::move(c));
  return *this;
}

Query& Query::WhereNot(std::string key, std::string value) {
  Where(std::move(key), std::move(value));
  detect_.where.back().op = Op::kNe;
  return *this;
}

Query& Query::Where(std::string key, std::string op, double number) {
  AttributeConstraint c;
  c.key = std::move(key);
  c.op = ParseOp(op, c.key);
  c.number = number;
  detect_.where.push_back(std::move(c));
  return *this;
}

Query& Query::InState(std::string state) {
  if (!states_set_) detect_.states.clear();
  states_set_ = true;
  if (state == "any") {
    detect_.states.clear();
    return *this;
  }
  const auto& states = ObjectStateNames();
  if (std::find(states.begin(), states.end(), state) == states.end()) {
    throw ConfigError("state: '" + state + "' (expected present, occluded, gone or any)");
  }
  detect_.states.push_back(std::move(state));
  return *this;
}

Query& Query::SeenAfter(std::int64_t ns) {
  detect_.seen_after_ns = ns;
  return *this;
}
Query& Query::SeenBefore(std::int64_t ns) {
  detect_.seen_before_ns = ns;
  return *this;
}
Query& Query::Partial(bool partial) {
  detect_.partial = partial;
  return *this;
}
Query& Query::Offset(std::size_t offset) {
  detect_.offset = offset;
  return *this;
}

Query& Query::Limit(std::size_t limit) {
  detect_.limit = limit;
  return *this;
}

Query& Query::Relate(SpatialRelation::Kind kind, std::string target, std::optional<Eigen::Vector3d> viewer) {
  if (target.empty()) throw ConfigError(std::string(RelationName(kind)) + ": names no object or region");
  if (viewer && !viewer->allFinite()) throw ConfigError(std::string(RelationName(kind)) + ".from: not finite");
  relations_.push_back({kind, std::move(target), viewer});
  return *this;
}
Query& Query::On(std::string object_or_location) {
  return Relate(SpatialRelation::Kind::kOn, std::move(object_or_location), std::nullopt);
}
Query& Query::NextTo(std::string object) { return Relate(SpatialRelation::Kind::kNextTo, std::move(object), std::nullopt); }
Query& Query::LeftOf(std::string object, std::optional<Eigen::Vector3d> viewer) {
  return Relate(SpatialRelation::Kind::kLeftOf, std::move(object), viewer);
}
Query& Query::RightOf(std::string object, std::optional<Eigen::Vector3d> viewer) {
  return Relate(SpatialRelation::Kind::kRightOf, std::move(object), viewer);
}
Query& Query::Inside(std::string region) { return Relate(SpatialRelation::Kind::kInside, std::move(region), std::nullopt); }

const Query& Query::Validated(const AttributeCatalogue& catalogue) const {
  for (const auto& c : detect_.where) {
    const auto* entry = catalogue.Find(c.key);
    if (!entry) throw ConfigError("unknown attribute '" + c.key + "' (known: " + catalogue.KeyList() + ")");
    if (entry->numeric && !c.numeric()) {
      throw ConfigError(c.key + ": a number attribute; compare it with a number (e.g. {\"<\": 0.5})");
    }
    if (!entry->numeric && c.numeric()) {
      throw ConfigError(c.key + ": a symbolic attribute; give a value" +
                        (entry->values.empty() ? std::string() : " (one of " + Join(entry->values) + ")"));
    }
    if (!entry->numeric && !entry->values.empty() &&
        std::find(entry->values.begin(), entry->values.end(), c.value) == entry->values.end()) {
      throw ConfigError(c.key + ": unknown value '" + c.value + "' (one of " + Join(entry->values) + ")");
    }
  }
  return *this;
}

Query ParseJsonQuery(const std::string& text) {
  CheckDepth(text);
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::parse_error& e) {
    throw ConfigError(std::string("query: not JSON: ") + e.what());
  }
  if (!doc.is_object() || doc.size() != 1) {
    throw ConfigError("query: expected {\"detect\": {...}}, {\"examine\": {...}} or {\"expect\": {...}}");
  }
  const std::string kind = doc.begin().key();
  const json& body = doc.begin().value();
  if (kind != "detect") throw ConfigError("query: '" + kind + "' (expected detect)");
  if (!body.is_object()) throw ConfigError("query: detect: expected an object of evidences");
  Query q = Query::Detect();
  for (const auto& [key, value] : body.items()) {
    const std::string where = "query: detect." + key;
    if (key == "state") {
      if (!value.is_string()) throw ConfigError(where + ": expected present, occluded, gone or any");
      q.InState(value.get<std::string>());
    } else if (key == "seen_after") {
      q.SeenAfter(ReadNs(value, where));
    } else if (key == "seen_before") {
      q.SeenBefore(ReadNs(value, where));
    } else if (key == "match") {
      if (value != "partial" && value != "all") throw ConfigError(where + ": expected \"all\" or \"partial\"");
      q.Partial(value == "partial");
    } else if (key == "limit") {
      if (!value.is_number_unsigned()) throw ConfigError(where + ": expected a count");
      q.Limit(value.get<std::size_t>());
    } else if (key == "offset") {
      if (!value.is_number_unsigned()) throw ConfigError(where + ": expected a count");
      q.Offset(value.get<std::size_t>());
    } else if (key == "on" || key == "next_to" || key == "inside") {
      if (!value.is_string()) {
        throw ConfigError(where + (key == "inside" ? ": expected a region's name" : ": expected an object's identity") +
                          (key == "on" ? " or a location" : ""));
      }
      if (key == "on") q.On(value.get<std::string>());
      if (key == "next_to") q.NextTo(value.get<std::string>());
      if (key == "inside") q.Inside(value.get<std::string>());
    } else if (key == "left_of" || key == "right_of") {
      std::string object;
      std::optional<Eigen::Vector3d> viewer;
      if (value.is_string()) {
        object = value.get<std::string>();
      } else if (value.is_object()) {
        for (const auto& [field, v] : value.items()) {
          if (field == "object" && v.is_string()) {
            object = v.get<std::string>();
          } else if (field == "from" && v.is_array() && v.size() == 3 &&
                     std::all_of(v.begin(), v.end(), [](const json& x) { return x.is_number(); })) {
            viewer = Eigen::Vector3d(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
          } else {
            throw ConfigError(where + "." + field + (field == "object"  ? ": expected an object's identity"
                                                     : field == "from" ? ": expected [x, y, z]"
                                                                       : ": unknown key (expected object, from)"));
          }
        }
        if (object.empty()) throw ConfigError(where + ".object: missing");
      } else {
        throw ConfigError(where + ": expected an object's identity or {\"object\": ..., \"from\": [x, y, z]}");
      }
      if (key == "left_of") {
        q.LeftOf(object, viewer);
      } else {
        q.RightOf(object, viewer);
      }
    } else if (value.is_string()) {
      q.Where(key, value.get<std::string>());
    } else if (value.is_number()) {
      q.Where(key, "=", value.get<double>());
    } else if (value.is_object() && !value.empty()) {
      for (const auto& [op, operand] : value.items()) {
        if (operand.is_number()) {
          q.Where(key, op, operand.get<double>());
        } else if (operand.is_string() && op == "!=") {
          q.WhereNot(key, operand.get<std::string>());
        } else if (operand.is_string() && (op == "=" || op == "==")) {
          q.Where(key, operand.get<std::string>());
        } else {
          throw ConfigError(where + "." + op + ": expected a number (or a value with = and !=)");
        }
      }
    } else {
      throw ConfigError(where + ": expected a value, a number or {\"<\": number}");
    }
  }
  return q;
}

namespace {

// A relation's object, as the memory holds it.
ObjectPose TargetPose(const std::optional<StoredObject>& target, const SpatialRelation& r) {
  if (!target) throw ConfigError(std::string(RelationName(r.kind)) + ": no remembered object '" + r.target + "'");
  if (target->pose.frame.empty()) {
    throw ConfigError(std::string(RelationName(r.kind)) + ": object '" + r.target + "' has no pose");
  }
  return target->pose;
}

// One relation, resolved against the memory and map: what each answer's
// pose must satisfy.
struct ResolvedRelation {
  SpatialRelation relation;
  ObjectPose target;                        // object relations
  const SemanticRegion* region = nullptr;   // inside
  Eigen::Vector3d viewer = Eigen::Vector3d::Zero();

  bool Holds(const ObjectMatch& m) const {
    if (m.id == relation.target) return false;
    switch (relation.kind) {
      case SpatialRelation::Kind::kOn:
        return spatial::On(m.pose, target);
      case SpatialRelation::Kind::kNextTo:
        return spatial::NextTo(m.pose, target);
      case SpatialRelation::Kind::kLeftOf:
        return spatial::LeftOf(m.pose, target, viewer);
      case SpatialRelation::Kind::kRightOf:
        return spatial::RightOf(m.pose, target, viewer);
      case SpatialRelation::Kind::kInside:
        return spatial::Inside(m.pose, *region);
    }
    return false;
  }
};

std::string RegionNames(const SemanticMap& map) {
  std::string out;
  for (const auto& r : map.regions) out += (out.empty() ? "" : ", ") + r.name;
  return out;
}

}  // namespace

ObjectQueryResult AnswerQuery(const Query& query, const PerceptualMemory& memory, const SemanticMap* map) {
  ObjectQuery detect = query.detect();
  std::vector<ResolvedRelation> relations;
  for (const SpatialRelation& r : query.relations()) {
    ResolvedRelation resolved{r, {}, nullptr, Eigen::Vector3d::Zero()};
    const std::string name = RelationName(r.kind);
    if (r.kind == SpatialRelation::Kind::kInside) {
      if (!map) throw ConfigError("inside: needs a semantic map (--map FILE)");
      resolved.region = map->Find(r.target);
      if (!resolved.region) {
        throw ConfigError("inside: no region '" + r.target + "' in the semantic map (regions: " + RegionNames(*map) + ")");
      }
      relations.push_back(std::move(resolved));
      continue;
    }
    const std::optional<StoredObject> target = memory.FindObject(r.target);
    if (r.kind == SpatialRelation::Kind::kOn && !target) {
      // On a place, not an object: where the object was seen.
      AttributeConstraint location;
      location.key = "location";
      location.value = r.target;
      detect.where.push_back(std::move(location));
      continue;
    }
    resolved.target = TargetPose(target, r);
    if (r.kind == SpatialRelation::Kind::kLeftOf || r.kind == SpatialRelation::Kind::kRightOf) {
      if (r.viewer) {
        resolved.viewer = *r.viewer;
      } else if (resolved.target.frame != "sensor") {
        throw ConfigError(name + ": objects in the " + resolved.target.frame +
                          " frame need the viewer's position ({\"object\": ..., \"from\": [x, y, z]})");
      }
    }
    relations.push_back(std::move(resolved));
  }
  if (relations.empty()) return memory.FindObjects(detect);
  const std::size_t limit = detect.limit, offset = detect.offset;
  detect.limit = detect.offset = 0;  // the relations pick among every match
  ObjectQueryResult result = memory.FindObjects(detect);
  auto& objects = result.objects;
  objects.erase(std::remove_if(objects.begin(), objects.end(),
                               [&](const ObjectMatch& m) {
                                 return !std::all_of(relations.begin(), relations.end(),
                                                     [&](const ResolvedRelation& r) { return r.Holds(m); });
                               }),
                objects.end());
  KeepPage(objects, offset, limit);
  return result;
}

nlohmann::ordered_json ObjectMatchJson(const ObjectMatch& m, const AttributeCatalogue& catalogue, std::int64_t now_ns) {
  json o;
  o["identity"] = m.id;
  o["state"] = m.state;
  o["pose"] = {{"frame", m.pose.frame},
               {"position", {m.pose.position.x(), m.pose.position.y(), m.pose.position.z()}},
               {"orientation",
                {m.pose.orientation[0], m.pose.orientation[1], m.pose.orientation[2], m.pose.orientation[3]}},
               {"extent", {m.pose.extent.x(), m.pose.extent.y(), m.pose.extent.z()}}};
  o["first_seen_ns"] = m.first_seen_ns;
  o["last_seen_ns"] = m.last_seen_ns;
  o["matched"] = m.matched;
  // Values by key, as `percas run` writes them: a list feature (color) as
  // an array, others as the value (several only if the object has them).
  std::map<std::string, std::vector<const ObjectAttribute*>> by_key;
  for (const auto& a : m.attributes) by_key[a.key].push_back(&a);
  json provenance = json::object();
  for (const auto& [key, values] : by_key) {
    const auto* entry = catalogue.Find(key);
    const auto value_of = [](const ObjectAttribute& a) { return a.numeric() ? json(a.number) : json(a.value); };
    if ((entry && entry->list) || values.size() > 1) {
      json list = json::array();
      for (const auto* a : values) list.push_back(value_of(*a));
      o[key] = std::move(list);
    } else {
      o[key] = value_of(*values.front());
    }
    json sources = json::array();
    for (const auto* a : values) {
      sources.push_back({{"value", value_of(*a)},
                         {"annotator", a->annotator},
                         {"confidence", a->confidence},
                         {"frame_index", a->frame_index},
                         {"frame_id", a->frame_id},
                         {"stamp_ns", a->stamp_ns},
                         {"age_s", a->stamp_ns ? json(static_cast<double>(now_ns - a->stamp_ns) * 1e-9) : json(nullptr)}});
    }
    provenance[key] = std::move(sources);
  }
  o["provenance"] = std::move(provenance);
  return o;
}

json PlanStepsJson(const QueryPlan& plan) {
  json steps = json::array();
  for (const auto& s : plan.steps) steps.push_back({{"annotator", s.annotator}, {"reason", s.reason}});
  return steps;
}

std::string AnswerJson(const ObjectQueryResult& result, const AttributeCatalogue& catalogue, std::int64_t now_ns,
                       const QueryPlan* plan) {
  json objects = json::array();
  for (const ObjectMatch& m : result.objects) objects.push_back(ObjectMatchJson(m, catalogue, now_ns));
  json out;
  out["objects"] = std::move(objects);
  out["examined"] = result.examined;
  if (plan) out["plan"] = PlanStepsJson(*plan);
  return out.dump(-1, ' ', false, json::error_handler_t::replace);
}

}  // namespace percas
