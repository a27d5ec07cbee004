#pragma once

// Internal: the type-system visitors that write feature structures into
// libbson documents and read them back (the helpers they share with the
// codec are in bson_helpers.h).

#include "bson_helpers.h"
#include "percas/types/feature_structure.h"

namespace percas::bson_detail {

// Writes `value`'s features (an annotation, or any struct with Serialize
// wrapped in detail::StructRef) into `doc`, an open document.
void WriteFeatures(bson_t* doc, StructAccess& value);

// What a document may hold beside the features being read.
enum class OtherFields {
  kRefused,  // an annotation's document: anything else is an error
  kAllowed,  // a document shared with other fields (the codec's views)
};
// Reads `value`'s features from the document `iter` points into (from
// bson_iter_recurse or bson_iter_init); `path` names it in errors.
void ReadFeatures(const bson_iter_t& doc, StructAccess& value, const std::string& path,
                  OtherFields others = OtherFields::kRefused);

template <class T>
void WriteStruct(bson_t* doc, T& value) {
  detail::StructRef<T> ref(value);
  WriteFeatures(doc, ref);
}
// `value` as the sub-document `key` of `parent`.
template <class T>
void AppendStruct(bson_t* parent, const char* key, T& value) {
  bson_t child;
  bson_append_document_begin(parent, key, -1, &child);
  WriteStruct(&child, value);
  bson_append_document_end(parent, &child);
}
template <class T>
void ReadStruct(const bson_iter_t& doc, T& value, const std::string& path, OtherFields others = OtherFields::kRefused) {
  detail::StructRef<T> ref(value);
  ReadFeatures(doc, ref, path, others);
}

}  // namespace percas::bson_detail
