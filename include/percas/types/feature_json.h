#pragma once

#include <string>

#include "percas/types/feature_structure.h"

namespace percas {

// A feature structure as a JSON object: scalars as numbers, enums by name,
// vectors as arrays, matrices as arrays of rows, ndarrays as
// {"dtype", "shape", "data"}, references as annotation ids (null when unset).
std::string FeaturesToJson(FeatureStructure& value);
// Fills `value` from such JSON; throws TypeError naming the feature at fault
// (missing, wrong kind, enum name outside its domain, wrong matrix size).
void FeaturesFromJson(const std::string& json, FeatureStructure& value);

}  // namespace percas
