#pragma once

#include <nlohmann/json.hpp>

#include "percas/types/feature_structure.h"

namespace percas::detail {

nlohmann::ordered_json ToJsonValue(StructAccess& value);
void FromJsonValue(const nlohmann::ordered_json& json, StructAccess& value, const std::string& path);

}  // namespace percas::detail
