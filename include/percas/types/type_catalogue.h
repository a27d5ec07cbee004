#pragma once

#include <string>
#include <vector>

#include "percas/types/feature_structure.h"
#include "percas/types/type_info.h"

namespace percas {

// One line per feature, indented for nested structs; stable text that the
// checked-in typesystem/catalogue.txt is compared against, so a change to a
// stored type shows in review.
std::string DescribeType(const TypeInfo& type);
std::string DescribeTypes(const std::vector<const TypeInfo*>& types);

// Checks a type declaration: unique, non-empty feature names; enum values
// within their domain. Throws TypeError naming the type and feature.
void CheckTypeDeclaration(const TypeInfo& type);

}  // namespace percas
