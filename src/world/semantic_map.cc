#include "percas/world/semantic_map.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "percas/error.h"

namespace percas {
namespace {

std::string Where(const std::string &origin, const YAML::Node &node) {
  const YAML::Mark mark = node.Mark();
  if (mark.line < 0)
    return origin;
  return origin + ":" + std::to_string(mark.line + 1) + ":" +
         std::to_string(mark.column + 1);
}

void CheckKeys(const std::string &origin, const YAML::Node &map,
               const std::set<std::string> &allowed,
               const std::string &context) {
  std::set<std::string> seen;
  for (const auto &entry : map) {
    if (!entry.first.IsScalar())
      throw ConfigError(Where(origin, entry.first) + ": " + context +
                        "a key must be a name");
    const std::string key = entry.first.as<std::string>();
    if (!seen.insert(key).second) {
      throw ConfigError(Where(origin, entry.first) + ": " + context + key +
                        ": given twice");
    }
    if (!allowed.count(key)) {
      std::string list;
      for (const auto &a : allowed)
        list += (list.empty() ? "" : ", ") + a;
      throw ConfigError(Where(origin, entry.first) + ": " + context + key +
                        ": unknown key (expected one of: " + list + ")");
    }
  }
}

Eigen::Vector3d Vector3(const std::string &origin, const YAML::Node &node,
                        const std::string &key) {
  if (!node.IsSequence() || node.size() != 3) {
    throw ConfigError(Where(origin, node) + ": " + key +
                      ": expected a list of three numbers [x, y, z]");
  }
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) {
    try {
      v[i] = node[i].as<double>();
    } catch (const YAML::Exception &) {
      throw ConfigError(Where(origin, node[i]) + ": " + key + ": '" +
                        node[i].Scalar() + "' is not a number");
    }
    if (!std::isfinite(v[i]))
      throw ConfigError(Where(origin, node[i]) + ": " + key + ": not finite");
  }
  return v;
}

std::string Scalar(const std::string &origin, const YAML::Node &node,
                   const std::string &key) {
  if (!node.IsScalar() || node.Scalar().empty()) {
    throw ConfigError(Where(origin, node) + ": " + key + ": expected a name");
  }
  return node.Scalar();
}

void ParseExpected(const std::string &origin, const YAML::Node &list,
                   SemanticMap &map) {
  if (!list.IsSequence())
    throw ConfigError(Where(origin, list) +
                      ": expected: expected a list of objects");
  for (std::size_t i = 0; i < list.size(); ++i) {
    const YAML::Node e = list[i];
    const std::string context = "expected[" + std::to_string(i) + "].";
    if (!e.IsMap())
      throw ConfigError(Where(origin, e) + ": " +
                        context.substr(0, context.size() - 1) +
                        ": expected a mapping");
    CheckKeys(origin, e, {"name", "region", "where"}, context);
    for (const char *required : {"region", "where"}) {
      if (!e[required])
        throw ConfigError(Where(origin, e) + ": " + context + required +
                          ": missing");
    }
    ExpectedObject object;
    object.origin = Where(origin, e);
    object.name = e["name"] ? Scalar(origin, e["name"], context + "name")
                            : context.substr(0, context.size() - 1);
    object.region = Scalar(origin, e["region"], context + "region");
    if (!map.Find(object.region)) {
      std::string names;
      for (const auto &r : map.regions)
        names += (names.empty() ? "" : ", ") + r.name;
      throw ConfigError(Where(origin, e["region"]) + ": " + context +
                        "region: '" + object.region +
                        "' is no region of the map (regions: " + names + ")");
    }
    const YAML::Node where = e["where"];
    if (!where.IsMap() || where.size() == 0) {
      throw ConfigError(Where(origin, where) + ": " + context +
                        "where: expected attribute: value pairs");
    }
    for (const auto &pair : where) {
      const std::string key = Scalar(origin, pair.first, context + "where");
      object.where.emplace_back(
          key, Scalar(origin, pair.second, context + "where." + key));
    }
    map.expected.push_back(std::move(object));
  }
}

} // namespace

bool SemanticRegion::Contains(const Eigen::Vector3d &p, double margin) const {
  const Eigen::Vector3d d = p - center;
  const double c = std::cos(yaw), s = std::sin(yaw);
  const Eigen::Vector3d local(c * d.x() + s * d.y(), -s * d.x() + c * d.y(),
                              d.z());
  return (local.cwiseAbs().array() <= (size / 2).array() + margin).all();
}

const SemanticRegion *SemanticMap::Find(const std::string &name) const {
  for (const auto &region : regions) {
    if (region.name == name)
      return &region;
  }
  return nullptr;
}

const SemanticRegion *SemanticMap::Locate(const Eigen::Vector3d &world_point,
                                          double margin) const {
  const SemanticRegion *best = nullptr;
  for (const auto &region : regions) {
    if (!region.Contains(world_point, margin))
      continue;
    if (!best || region.size.prod() < best->size.prod())
      best = &region;
  }
  return best;
}

SemanticMap ParseSemanticMap(const std::string &yaml_text,
                             const std::string &origin) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception &e) {
    throw ConfigError(origin + ":" + std::to_string(e.mark.line + 1) + ":" +
                      std::to_string(e.mark.column + 1) +
                      ": not valid YAML: " + e.msg);
  }
  if (!root.IsMap())
    throw ConfigError(origin +
                      ": a semantic map is a mapping with the key 'regions'");
  CheckKeys(origin, root, {"regions", "expected"}, "");
  const YAML::Node regions = root["regions"];
  if (!regions || !regions.IsSequence() || regions.size() == 0) {
    throw ConfigError(origin +
                      ": regions: expected a non-empty list of regions");
  }
  SemanticMap map;
  std::set<std::string> names;
  for (std::size_t i = 0; i < regions.size(); ++i) {
    const YAML::Node r = regions[i];
    const std::string context = "regions[" + std::to_string(i) + "].";
    if (!r.IsMap())
      throw ConfigError(Where(origin, r) + ": " +
                        context.substr(0, context.size() - 1) +
                        ": expected a mapping");
    CheckKeys(origin, r, {"name", "center", "size", "yaw"}, context);
    for (const char *required : {"name", "center", "size"}) {
      if (!r[required])
        throw ConfigError(Where(origin, r) + ": " + context + required +
                          ": missing");
    }
    SemanticRegion region;
    // `name:` with no value reads as the string "null" through as<std::string>.
    if (!r["name"].IsScalar() || r["name"].Scalar().empty()) {
      throw ConfigError(Where(origin, r["name"].IsNull() ? r : r["name"]) +
                        ": " + context + "name: empty");
    }
    region.name = r["name"].Scalar();
    if (!names.insert(region.name).second) {
      throw ConfigError(Where(origin, r["name"]) + ": " + context + "name: '" +
                        region.name + "' is used twice");
    }
    region.center = Vector3(origin, r["center"], context + "center");
    region.size = Vector3(origin, r["size"], context + "size");
    if ((region.size.array() <= 0).any()) {
      throw ConfigError(Where(origin, r["size"]) + ": " + context +
                        "size: every side must be positive");
    }
    if (r["yaw"]) {
      try {
        region.yaw = r["yaw"].as<double>();
      } catch (const YAML::Exception &) {
        throw ConfigError(Where(origin, r["yaw"]) + ": " + context + "yaw: '" +
                          r["yaw"].Scalar() + "' is not a number");
      }
      if (!std::isfinite(region.yaw)) {
        throw ConfigError(Where(origin, r["yaw"]) + ": " + context + "yaw: '" +
                          r["yaw"].Scalar() + "' is not finite");
      }
    }
    map.regions.push_back(std::move(region));
  }
  if (const YAML::Node expected = root["expected"])
    ParseExpected(origin, expected, map);
  return map;
}

SemanticMap LoadSemanticMap(const std::string &path) {
  std::ifstream in(path);
  if (!in)
    throw IoError(path + ": cannot open the semantic map");
  std::stringstream text;
  text << in.rdbuf();
  return ParseSemanticMap(text.str(), path);
}

} // namespace percas
