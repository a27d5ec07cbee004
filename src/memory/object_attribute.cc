#include "percas/memory/object_attribute.h"

#include <algorithm>
#include <set>

#include "percas/cas/cas.h"
#include "percas/error.h"
#include "percas/types/feature_visitor.h"

namespace percas {
namespace {

// Collects the values of one top-level feature: an enum's name, a string,
// a number, each element of a fixed-size vector or matrix, or each element
// of a list of those. Other kinds (nested structs, arrays) hold no
// attribute value and are skipped.
class FeatureValues final : public FeatureVisitor {
 public:
  explicit FeatureValues(std::string_view feature) : feature_(feature) {}

  void VisitScalar(const Feature& f, ScalarType type, void* value) override {
    if (!Wanted(f)) return;
    double x = 0;
    DispatchScalarType(type, [&](auto tag) {
      using T = typename decltype(tag)::type;
      x = static_cast<double>(*static_cast<const T*>(value));
    });
    numbers.push_back(x);
  }
  void VisitString(const Feature& f, std::string& value) override {
    if (Wanted(f)) symbols.push_back(value);
  }
  void VisitEnum(const Feature& f, int& index, const std::vector<std::string_view>& names) override {
    if (Wanted(f) && index >= 0 && index < static_cast<int>(names.size())) symbols.emplace_back(names[index]);
  }
  // A fixed-size vector or matrix (a position, a quaternion): each element
  // a number, in storage order.
  void VisitMatrix(const Feature& f, const MatrixRef& m) override {
    if (!Wanted(f)) return;
    DispatchScalarType(m.scalar, [&](auto tag) {
      using T = typename decltype(tag)::type;
      const auto* data = static_cast<const T*>(m.data);
      for (int i = 0; i < m.rows * m.cols; ++i) numbers.push_back(static_cast<double>(data[i]));
    });
  }
  void VisitArray(const Feature& f, ArrayAccess& array) override {
    if (depth_ > 0 || f.name != feature_) return;
    ++depth_;
    in_array_ = true;
    for (std::size_t i = 0; i < array.size(); ++i) array.VisitElement(i, *this, f);
    in_array_ = false;
    --depth_;
  }
  void VisitNumericArray(const Feature&, NumericArray&) override {}
  void VisitStruct(const Feature&, StructAccess&) override {}
  void VisitReference(const Feature&, FsRef&) override {}

  std::vector<std::string> symbols;
  std::vector<double> numbers;

 private:
  bool Wanted(const Feature& f) const { return in_array_ || (depth_ == 0 && f.name == feature_); }
  std::string_view feature_;
  int depth_ = 0;
  bool in_array_ = false;
};

}  // namespace

AttributeSource ParseAttributeSource(const std::string& key, const std::string& declared, bool numeric) {
  const auto dot = declared.rfind('.');
  if (dot == std::string::npos || dot == 0 || dot + 1 == declared.size()) {
    throw ConfigError("attribute '" + key + "': '" + declared + "' is not <TypeName>.<feature>");
  }
  return {key, declared.substr(0, dot), declared.substr(dot + 1), numeric};
}

std::vector<ObjectAttribute> AttributesOf(const Cas& cas, const Hypothesis& hypothesis,
                                          const std::vector<AttributeSource>& sources) {
  std::vector<ObjectAttribute> out;
  for (const AttributeSource& source : sources) {
    const Annotation* last = nullptr;
    for (const Annotation& a : hypothesis.annotations()) {
      if (a.value->type_name() == source.type_name) last = &a;
    }
    if (!last) continue;
    FeatureValues values(source.feature);
    last->value->Accept(values);
    ObjectAttribute base;
    base.key = source.key;
    base.confidence = last->confidence;
    base.annotator = last->annotator;
    base.frame_index = static_cast<std::int64_t>(cas.frame_index());
    base.frame_id = cas.frame_id();
    base.stamp_ns = cas.stamp_ns();
    if (source.numeric) {
      for (double x : values.numbers) {
        ObjectAttribute a = base;
        a.number = x;
        out.push_back(std::move(a));
      }
    } else {
      for (auto& s : values.symbols) {
        if (s.empty()) continue;  // an unnamed value is no evidence
        ObjectAttribute a = base;
        a.value = std::move(s);
        out.push_back(std::move(a));
      }
    }
  }
  return out;
}

std::vector<ObjectAttribute> MergeAttributes(const std::vector<ObjectAttribute>& previous,
                                             const std::vector<ObjectAttribute>& seen) {
  std::set<std::string> renewed;
  for (const auto& a : seen) renewed.insert(a.key);
  std::vector<ObjectAttribute> out;
  for (const auto& a : previous) {
    if (!renewed.count(a.key)) out.push_back(a);
  }
  out.insert(out.end(), seen.begin(), seen.end());
  return out;
}

}  // namespace percas
