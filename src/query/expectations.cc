#include "percas/query/expectations.h"

#include <nlohmann/json.hpp>

#include "percas/error.h"
#include "percas/memory/perceptual_memory.h"
#include "percas/query/query.h"
#include "percas/query/spatial_relation.h"
#include "percas/world/semantic_map.h"
#include "query/answer_json.h"

namespace percas {
namespace {

std::string LocationOf(const ObjectMatch &m) {
  for (const auto &a : m.attributes) {
    if (a.key == "location" && !a.value.empty())
      return a.value;
  }
  return "";
}

// The region an object is in: by its world pose when it has one, else by
// where it was seen.
std::string RegionOf(const ObjectMatch &m, const SemanticMap &map) {
  if (m.pose.frame == "world") {
    const SemanticRegion *region = map.Locate(m.pose.position);
    return region ? region->name : "";
  }
  return LocationOf(m);
}

bool IsIn(const ObjectMatch &m, const SemanticRegion &region) {
  if (m.pose.frame == "world")
    return spatial::Inside(m.pose, region);
  return LocationOf(m) == region.name;
}

} // namespace

const char *StatusName(ExpectationReport::Status status) {
  switch (status) {
  case ExpectationReport::Status::kInPlace:
    return "in_place";
  case ExpectationReport::Status::kMisplaced:
    return "misplaced";
  case ExpectationReport::Status::kMissing:
    return "missing";
  }
  return "?";
}

ExpectationReport CheckExpectations(const SemanticMap &map,
                                    const PerceptualMemory &memory,
                                    const AttributeCatalogue &catalogue,
                                    const std::string &only_region) {
  if (!only_region.empty() && !map.Find(only_region)) {
    throw ConfigError("expect.region: no region '" + only_region +
                      "' in the semantic map");
  }
  ExpectationReport report;
  for (const ExpectedObject &expected : map.expected) {
    if (!only_region.empty() && expected.region != only_region)
      continue;
    Query query = Query::Detect().InState("present").InState("occluded");
    for (const auto &[key, value] : expected.where)
      query.Where(key, value);
    try {
      query.Validated(catalogue);
    } catch (const ConfigError &e) {
      throw ConfigError(expected.origin + ": " + expected.name + ": " +
                        e.what());
    }
    ObjectQueryResult found = memory.FindObjects(query.detect());
    report.examined += found.examined;
    const SemanticRegion &region = *map.Find(expected.region);
    ExpectationReport::Entry entry;
    entry.name = expected.name;
    entry.region = expected.region;
    for (ObjectMatch &m : found.objects) {
      if (IsIn(m, region))
        entry.objects.push_back(std::move(m));
    }
    if (!entry.objects.empty()) {
      entry.status = ExpectationReport::Status::kInPlace;
    } else if (!found.objects.empty()) {
      entry.status = ExpectationReport::Status::kMisplaced;
      entry.objects = std::move(found.objects);
    }
    for (const auto &m : entry.objects)
      entry.found_in.push_back(RegionOf(m, map));
    report.entries.push_back(std::move(entry));
  }
  return report;
}

std::string ExpectationJson(const ExpectationReport &report,
                            const AttributeCatalogue &catalogue,
                            std::int64_t now_ns) {
  using OrderedJson = nlohmann::ordered_json;
  OrderedJson entries = OrderedJson::array();
  int counts[3] = {0, 0, 0};
  for (const auto &e : report.entries) {
    ++counts[static_cast<int>(e.status)];
    OrderedJson objects = OrderedJson::array();
    for (std::size_t k = 0; k < e.objects.size(); ++k) {
      OrderedJson o = ObjectMatchJson(e.objects[k], catalogue, now_ns);
      o["found_in"] =
          e.found_in[k].empty() ? OrderedJson(nullptr) : OrderedJson(e.found_in[k]);
      objects.push_back(std::move(o));
    }
    entries.push_back({{"name", e.name},
                       {"region", e.region},
                       {"status", StatusName(e.status)},
                       {"objects", objects}});
  }
  OrderedJson out;
  out["expectations"] = std::move(entries);
  out["in_place"] = counts[0];
  out["misplaced"] = counts[1];
  out["missing"] = counts[2];
  out["examined"] = report.examined;
  return out.dump(-1, ' ', false, OrderedJson::error_handler_t::replace);
}

} // namespace percas
