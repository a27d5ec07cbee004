#pragma once

#include <nlohmann/json.hpp>

#include "percas/types/feature_structure.h"

namespace percas::detail {

nlohmann::json ToJsonValue(StructAccess& value);
void FromJsonValue(const nlohmann::json& json, StructAccess& value, const std::string& path);

}  // namespace percas::detail
