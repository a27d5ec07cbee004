#pragma once

// Internal: the type-system visitors that write feature structures into
// libbson documents and read them back (the helpers they share with the
// codec are in bson_helpers.h).

#include "bson_helpers.h"
#include "percas/types/feature_structure.h"

namespace percas::bson_detail {

// Writes `value`'s features into `doc` (an open document).
void WriteFeatures(bson_t* doc, FeatureStructure& value);
// Reads `value`'s features from the document `iter` points into (from
// bson_iter_recurse or bson_iter_init); `path` names it in errors.
void ReadFeatures(const bson_iter_t& doc, FeatureStructure& value, const std::string& path);

}  // namespace percas::bson_detail
