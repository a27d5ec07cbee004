#include "percas/query/attribute_catalogue.h"

#include <algorithm>

#include "percas/memory/object_attribute.h"
#include "percas/registry.h"
#include "percas/types/feature_visitor.h"

namespace percas {
namespace {

// Whether the top-level feature `name` of a type is a list.
class ListProbe final : public FeatureVisitor {
 public:
  explicit ListProbe(std::string_view name) : name_(name) {}
  void VisitScalar(const Feature&, ScalarType, void*) override {}
  void VisitString(const Feature&, std::string&) override {}
  void VisitEnum(const Feature&, int&, const std::vector<std::string_view>&) override {}
  void VisitMatrix(const Feature&, const MatrixRef&) override {}
  void VisitArray(const Feature& f, ArrayAccess&) override { list |= f.name == name_; }
  void VisitNumericArray(const Feature&, NumericArray&) override {}
  void VisitStruct(const Feature&, StructAccess&) override {}
  void VisitReference(const Feature&, FsRef&) override {}
  bool list = false;

 private:
  std::string_view name_;
};

}  // namespace

AttributeCatalogue AttributeCatalogue::FromRegistry(const Registry& registry) {
  AttributeCatalogue catalogue;
  for (const AnnotatorDescription* d : registry.annotators()) {
    for (const auto& a : d->contract.attributes) {
      if (catalogue.Find(a.key)) continue;
      Entry e;
      e.key = a.key;
      e.feature = a.feature;
      e.annotator = d->name;
      e.doc = a.doc;
      e.numeric = a.numeric;
      for (const auto& domain : d->contract.domains) {
        if (domain.feature == a.feature) e.values = domain.values;
      }
      const AttributeSource source = ParseAttributeSource(a.key, a.feature, a.numeric);
      if (const TypeInfo* type = registry.FindType(source.type_name)) {
        auto prototype = type->create();
        ListProbe probe(source.feature);
        prototype->Accept(probe);
        e.list = probe.list;
      }
      catalogue.Add(std::move(e));
    }
  }
  return catalogue;
}

void AttributeCatalogue::Add(Entry entry) {
  const auto at = std::lower_bound(entries_.begin(), entries_.end(), entry.key,
                                   [](const Entry& e, const std::string& key) { return e.key < key; });
  entries_.insert(at, std::move(entry));
}

const AttributeCatalogue::Entry* AttributeCatalogue::Find(const std::string& key) const noexcept {
  for (const auto& e : entries_) {
    if (e.key == key) return &e;
  }
  return nullptr;
}

std::string AttributeCatalogue::KeyList() const {
  std::string out;
  for (const auto& e : entries_) out += (out.empty() ? "" : ", ") + e.key;
  return out.empty() ? "none: no loaded annotator declares an attribute" : out;
}

}  // namespace percas
