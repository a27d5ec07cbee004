#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "percas/memory/object_query.h"
#include "percas/query/attribute_catalogue.h"

namespace percas {

class PerceptualMemory;
struct SemanticMap;

// What the memory believes about each object the semantic map expects
// (docs/queries.md, expectations).
struct ExpectationReport {
  enum class Status { kInPlace, kMisplaced, kMissing };
  struct Entry {
    std::string name;
    std::string region; // where the map expects it
    Status status = Status::kMissing;
    std::vector<ObjectMatch>
        objects; // in place: those in the region; misplaced: those elsewhere
    std::vector<std::string>
        found_in; // per object: the region it is in, or "" (none the map has)
  };
  std::vector<Entry> entries;
  std::int64_t examined = 0; // objects compared over all expectations
};

const char *StatusName(ExpectationReport::Status status);

// Each expected object looked for as a detect query with its attributes,
// among present and occluded objects (a gone one is not there): in place
// when one is in its region, misplaced when the matches are all elsewhere,
// missing when none matches. An object is in a region when its world pose
// lies in it or, without a world pose, when its location attribute names
// it. `only_region`, when not empty, keeps the expectations of that region.
// Throws ConfigError naming the map's file:line for an unknown attribute
// or value.
ExpectationReport CheckExpectations(const SemanticMap &map,
                                    const PerceptualMemory &memory,
                                    const AttributeCatalogue &catalogue,
                                    const std::string &only_region = "");

// {"expectations": [{"name", "region", "status", "objects": [... with
// "found_in"]}], "in_place": N, "misplaced": N, "missing": N, "examined": N}.
std::string ExpectationJson(const ExpectationReport &report,
                            const AttributeCatalogue &catalogue,
                            std::int64_t now_ns);

} // namespace percas
