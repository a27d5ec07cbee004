#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>

#include "percas/query/query.h"

namespace percas {

// One answered object as AnswerJson writes it, for answers that embed
// objects (expectations, Prolog bindings).
nlohmann::ordered_json ObjectMatchJson(const ObjectMatch &m,
                                       const AttributeCatalogue &catalogue,
                                       std::int64_t now_ns);

// A plan's steps as answers carry them: [{"annotator", "reason"}, ...].
nlohmann::ordered_json PlanStepsJson(const QueryPlan &plan);

} // namespace percas
