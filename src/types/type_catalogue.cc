#include "percas/types/type_catalogue.h"

#include <set>
#include <sstream>

#include "percas/error.h"

namespace percas {
namespace {

// Describes features one line each. In `single` mode it describes exactly
// one value (an array element) and records its kind instead of a line.
class DescribeVisitor final : public FeatureVisitor {
 public:
  DescribeVisitor(std::string indent, bool single) : indent_(std::move(indent)), single_(single) {}

  void VisitScalar(const Feature& f, ScalarType type, void*) override {
    Put(f, std::string(ScalarTypeName(type)));
  }
  void VisitString(const Feature& f, std::string&) override { Put(f, "string"); }
  void VisitEnum(const Feature& f, int&, const std::vector<std::string_view>& names) override {
    std::string kind = "enum{";
    for (std::size_t i = 0; i < names.size(); ++i) {
      kind += (i ? "|" : "") + std::string(names[i]);
    }
    Put(f, kind + "}");
  }
  void VisitMatrix(const Feature& f, const MatrixRef& m) override {
    Put(f, "matrix<" + std::string(ScalarTypeName(m.scalar)) + "," + std::to_string(m.rows) + "x" +
               std::to_string(m.cols) + ">");
  }
  void VisitArray(const Feature& f, ArrayAccess& array) override {
    // The describer works on a default-constructed instance: grow the array
    // to one element to learn the element's kind.
    if (array.size() == 0) array.resize(1);
    DescribeVisitor element(indent_, true);
    array.VisitElement(0, element, f);
    nested_ = element.nested_;  // Put emits these lines under the array's line
    Put(f, "array<" + element.kind_ + ">");
  }
  void VisitNumericArray(const Feature& f, NumericArray&) override {
    Put(f, "ndarray(dtype, shape, little-endian data)");
  }
  void VisitStruct(const Feature& f, StructAccess& value) override {
    DescribeVisitor fields(indent_ + "  ", false);
    value.Accept(fields);
    const std::string_view name = value.struct_name();
    Put(f, name == "struct" ? std::string("struct") : "struct " + std::string(name));
    if (single_) {
      nested_ += fields.text_;
    } else {
      text_ += fields.text_;
    }
  }
  void VisitReference(const Feature& f, FsRef&) override { Put(f, "ref"); }

  const std::string& text() const { return text_; }
  const std::set<std::string>& names() const { return names_; }

 private:
  void Put(const Feature& f, const std::string& kind) {
    if (single_) {
      kind_ = kind;
      return;
    }
    if (f.name.empty()) throw TypeError("a feature has an empty name");
    if (!names_.insert(std::string(f.name)).second) {
      throw TypeError("feature '" + std::string(f.name) + "' is declared twice");
    }
    text_ += indent_ + std::string(f.name) + ": " + kind;
    if (f.since_version > 0) text_ += " (since version " + std::to_string(f.since_version) + ")";
    if (!f.doc.empty()) text_ += "  # " + std::string(f.doc);
    text_ += "\n" + nested_;
    nested_.clear();
  }

  std::string indent_;
  bool single_;
  std::string kind_;
  std::string nested_;  // lines of a struct element, emitted after the array's line
  std::string text_;
  std::set<std::string> names_;
};

}  // namespace

std::string DescribeType(const TypeInfo& type) {
  auto instance = type.create();
  DescribeVisitor visitor("  ", false);
  try {
    instance->Accept(visitor);
  } catch (const TypeError& e) {
    throw TypeError("type " + type.name + ": " + e.what());
  }
  std::string out = type.name + " v" + std::to_string(type.version) + "  # " + type.doc + "\n";
  return out + visitor.text();
}

std::string DescribeTypes(const std::vector<const TypeInfo*>& types) {
  std::string out;
  for (const auto* t : types) out += DescribeType(*t) + "\n";
  return out;
}

void CheckTypeDeclaration(const TypeInfo& type) {
  const auto dot = type.name.find('.');
  if (type.name.empty() || dot == std::string::npos || dot == 0 || dot + 1 == type.name.size()) {
    throw TypeError("type name '" + type.name + "' must be '<namespace>.<Name>'");
  }
  for (char c : type.name) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_')) {
      throw TypeError("type name '" + type.name + "' may only hold letters, digits, '_' and '.'");
    }
  }
  if (type.version < 1) throw TypeError("type " + type.name + ": version must be >= 1");
  if (!type.create) throw TypeError("type " + type.name + ": no factory");
  auto instance = type.create();
  if (instance->type_name() != type.name) {
    throw TypeError("type " + type.name + ": instances report the name '" +
                    std::string(instance->type_name()) + "'");
  }
  DescribeType(type);  // throws on empty or duplicate feature names
}

}  // namespace percas
