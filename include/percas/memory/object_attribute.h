#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "percas/types/feature_visitor.h"

namespace percas {

class Cas;
class Hypothesis;

// One attribute value of a remembered object, with where it came from: what
// queries match and answer (docs/queries.md). A symbolic value (color red)
// has `value`; a numeric one (volume_l 0.4) has `number` and an empty value.
struct ObjectAttribute {
  std::string key;
  std::string value;
  double number = std::numeric_limits<double>::quiet_NaN();
  float confidence = 1;    // the annotation's confidence
  std::string annotator;   // the step that annotated it
  std::int64_t frame_index = 0;
  std::string frame_id;
  std::int64_t stamp_ns = 0;  // when that frame was taken

  bool numeric() const noexcept { return value.empty(); }
  void Serialize(FeatureVisitor& v) {
    v("key", key, "attribute name as queries use it");
    v("value", value, "symbolic value; empty for a numeric one");
    v("number", number, "numeric value; NaN for a symbolic one");
    v("confidence", confidence, "confidence of the annotation it came from");
    v("annotator", annotator, "pipeline step that annotated it");
    v("frame_index", frame_index, "frame it was seen in");
    v("frame_id", frame_id, "that frame's id");
    v("stamp_ns", stamp_ns, "that frame's stamp, ns since the epoch");
  }
};

// Where a pipeline's queryable attributes come from (Contract::Attribute,
// resolved): the key, the annotation type and the feature holding it.
struct AttributeSource {
  std::string key;
  std::string type_name;
  std::string feature;
  bool numeric = false;
};

// Splits "<TypeName>.<feature>" (the type name holds dots itself); throws
// ConfigError naming `declared` when there is no feature part.
AttributeSource ParseAttributeSource(const std::string& key, const std::string& declared, bool numeric);

// The attributes a hypothesis' annotations hold, read generically through
// the type system (enum names, strings, numbers, and vectors of them: each
// element one value), the last annotation of a type counting; frame fields
// from `cas`.
std::vector<ObjectAttribute> AttributesOf(const Cas& cas, const Hypothesis& hypothesis,
                                          const std::vector<AttributeSource>& sources);

// `previous` with every key `seen` holds replaced by its values there:
// what an object's attributes are after one more sighting.
std::vector<ObjectAttribute> MergeAttributes(const std::vector<ObjectAttribute>& previous,
                                             const std::vector<ObjectAttribute>& seen);

}  // namespace percas
