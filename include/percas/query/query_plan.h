#pragma once

#include <map>
#include <string>
#include <vector>

#include "percas/cas/view.h"
#include "percas/pipeline/pipeline_config.h"
#include "percas/query/query.h"

namespace percas {

class Registry;

// The annotators a query needs on live frames, in the order they run.
struct QueryPlan {
  struct Step {
    std::string annotator;
    std::string reason;  // "color (asked)", "percas.Plane for ClusterExtractor", ...
  };
  std::vector<Step> steps;
};

// Measured mean milliseconds per frame, by annotator name: what `percas run
// --profile FILE` writes and `percas plan --costs FILE` reads.
using AnnotatorCosts = std::map<std::string, double>;

// {"annotators": {"NormalEstimator": {"mean_ms": 69.2, "runs": 12}, ...}}.
// Throws ConfigError naming the file and what is malformed.
AnnotatorCosts LoadAnnotatorCosts(const std::string& path);

// The smallest ordered set of annotators whose outputs cover the query's
// attributes, closed over their declared required reads (contracts), with
// the identity step last so that what they annotate reaches the memory.
// Where several annotators write a needed output, the one whose own needs
// add the fewest steps is chosen, then the first by name: deterministic.
// With `costs`, the one whose added steps take the least measured time
// (an unmeasured step counting as the measured ones' mean), then the
// fewest steps, then the name.
// Views `source` provides need no step. Throws ConfigError naming the
// output no annotator writes ("no annotator outputs percas.X, which Y
// reads") or the cycle ("A needs B needs A").
QueryPlan PlanQuery(const Query& query, const AttributeCatalogue& catalogue, const Registry& registry,
                    SourceKind source = SourceKind::kPcd, const AnnotatorCosts& costs = {});

// What is there before the first step: views, and annotation types (the
// stored object's hypothesis' and the scene's, when examining).
struct PlanInputs {
  std::vector<View> views;
  std::vector<std::string> types;
};

// The steps that (re)compute the attributes `keys` from `provided`: each
// key's annotator always, and what it needs that is not provided, closed
// over the contracts as PlanQuery does; no identity step. Throws
// ConfigError naming an unknown key or the need nothing provides.
QueryPlan PlanAttributes(const std::vector<std::string>& keys, const AttributeCatalogue& catalogue,
                         const Registry& registry, const PlanInputs& provided, const AnnotatorCosts& costs = {});

// The plan as a pipeline descriptor `percas run` takes (every parameter at
// its default), with the query and each step's reason as comments.
std::string PlanDescriptor(const QueryPlan& plan, const std::string& query_text, SourceKind source);

}  // namespace percas
