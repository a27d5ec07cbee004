#include "types/json_visitors.h"

#include <cmath>
#include <cstring>
#include <limits>

#include "percas/error.h"
#include "percas/types/feature_json.h"

namespace percas::detail {
namespace {

using json = nlohmann::ordered_json;

json ScalarToJson(ScalarType type, const void* value) {
  return DispatchScalarType(type, [value](auto tag) {
    using T = typename decltype(tag)::type;
    const T v = *static_cast<const T*>(value);
    if constexpr (std::is_floating_point_v<T>) return std::isfinite(v) ? json(v) : json(nullptr);
    return json(v);
  });
}

template <class T>
void IntegerFromJson(const json& j, void* out, const std::string& path) {
  if (!j.is_number_integer()) throw TypeError(path + ": expected an integer, got " + j.dump());
  if (j.is_number_unsigned()) {
    const auto v = j.get<std::uint64_t>();
    if (v > static_cast<std::uint64_t>(std::numeric_limits<T>::max())) {
      throw TypeError(path + ": " + j.dump() + " is out of range");
    }
    *static_cast<T*>(out) = static_cast<T>(v);
    return;
  }
  const auto v = j.get<std::int64_t>();
  if constexpr (std::is_unsigned_v<T>) {
    if (v < 0) throw TypeError(path + ": " + j.dump() + " is negative");
    if (static_cast<std::uint64_t>(v) > std::numeric_limits<T>::max()) {
      throw TypeError(path + ": " + j.dump() + " is out of range");
    }
  } else {
    if (v < std::numeric_limits<T>::min() || v > std::numeric_limits<T>::max()) {
      throw TypeError(path + ": " + j.dump() + " is out of range");
    }
  }
  *static_cast<T*>(out) = static_cast<T>(v);
}

template <class T>
void FloatFromJson(const json& j, void* out, const std::string& path) {
  if (j.is_null()) {  // non-finite values are written as null
    *static_cast<T*>(out) = std::numeric_limits<T>::quiet_NaN();
    return;
  }
  if (!j.is_number()) throw TypeError(path + ": expected a number, got " + j.dump());
  *static_cast<T*>(out) = j.get<T>();
}

void ScalarFromJson(const json& j, ScalarType type, void* out, const std::string& path) {
  DispatchScalarType(type, [&](auto tag) {
    using T = typename decltype(tag)::type;
    if constexpr (std::is_same_v<T, bool>) {
      if (!j.is_boolean()) throw TypeError(path + ": expected true or false, got " + j.dump());
      *static_cast<bool*>(out) = j.get<bool>();
    } else if constexpr (std::is_floating_point_v<T>) {
      FloatFromJson<T>(j, out, path);
    } else {
      IntegerFromJson<T>(j, out, path);
    }
  });
}

// Writes features into an object, or (single) one value into `result`.
class JsonWriter final : public FeatureVisitor {
 public:
  explicit JsonWriter(bool single) : single_(single), result_(single ? json() : json::object()) {}

  void VisitScalar(const Feature& f, ScalarType type, void* value) override {
    Put(f, ScalarToJson(type, value));
  }
  void VisitString(const Feature& f, std::string& value) override { Put(f, value); }
  void VisitEnum(const Feature& f, int& index, const std::vector<std::string_view>& names) override {
    if (index < 0 || static_cast<std::size_t>(index) >= names.size()) {
      throw TypeError(std::string(f.name) + ": enum value " + std::to_string(index) +
                      " is outside its domain");
    }
    Put(f, std::string(names[static_cast<std::size_t>(index)]));
  }
  void VisitMatrix(const Feature& f, const MatrixRef& m) override {
    const auto size = ScalarTypeSize(m.scalar);
    const auto* bytes = static_cast<const std::uint8_t*>(m.data);
    auto at = [&](int r, int c) {
      return ScalarToJson(m.scalar, bytes + (static_cast<std::size_t>(c) * m.rows + r) * size);
    };
    json out = json::array();
    if (m.cols == 1) {
      for (int r = 0; r < m.rows; ++r) out.push_back(at(r, 0));
    } else {
      for (int r = 0; r < m.rows; ++r) {
        json row = json::array();
        for (int c = 0; c < m.cols; ++c) row.push_back(at(r, c));
        out.push_back(std::move(row));
      }
    }
    Put(f, std::move(out));
  }
  void VisitArray(const Feature& f, ArrayAccess& array) override {
    json out = json::array();
    for (std::size_t i = 0; i < array.size(); ++i) {
      JsonWriter element(true);
      array.VisitElement(i, element, f);
      out.push_back(std::move(element.result_));
    }
    Put(f, std::move(out));
  }
  void VisitNumericArray(const Feature& f, NumericArray& array) override {
    json data = json::array();
    const auto size = ScalarTypeSize(array.dtype());
    for (std::size_t i = 0; i < array.element_count(); ++i) {
      data.push_back(ScalarToJson(array.dtype(), array.bytes().data() + i * size));
    }
    Put(f, json{{"dtype", ScalarTypeName(array.dtype())}, {"shape", array.shape()}, {"data", data}});
  }
  void VisitStruct(const Feature& f, StructAccess& value) override {
    JsonWriter fields(false);
    value.Accept(fields);
    Put(f, std::move(fields.result_));
  }
  void VisitReference(const Feature& f, FsRef& ref) override {
    Put(f, ref.valid() ? json(ref.id) : json(nullptr));
  }

  json& result() { return result_; }

 private:
  void Put(const Feature& f, json value) {
    if (single_) {
      result_ = std::move(value);
    } else {
      result_[std::string(f.name)] = std::move(value);
    }
  }
  bool single_;
  json result_;
};

class JsonReader final : public FeatureVisitor {
 public:
  JsonReader(const json& source, bool single, std::string path)
      : source_(source), single_(single), path_(std::move(path)) {}

  void VisitScalar(const Feature& f, ScalarType type, void* value) override {
    ScalarFromJson(Get(f), type, value, PathOf(f));
  }
  void VisitString(const Feature& f, std::string& value) override {
    const json& j = Get(f);
    if (!j.is_string()) throw TypeError(PathOf(f) + ": expected a string, got " + j.dump());
    value = j.get<std::string>();
  }
  void VisitEnum(const Feature& f, int& index, const std::vector<std::string_view>& names) override {
    const json& j = Get(f);
    if (!j.is_string()) throw TypeError(PathOf(f) + ": expected an enum name, got " + j.dump());
    const auto name = j.get<std::string>();
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (names[i] == name) {
        index = static_cast<int>(i);
        return;
      }
    }
    std::string domain;
    for (auto n : names) domain += (domain.empty() ? "" : ", ") + std::string(n);
    throw TypeError(PathOf(f) + ": '" + name + "' is not one of " + domain);
  }
  void VisitMatrix(const Feature& f, const MatrixRef& m) override {
    const json& j = Get(f);
    const auto size = ScalarTypeSize(m.scalar);
    auto* bytes = static_cast<std::uint8_t*>(m.data);
    const std::string shape = std::to_string(m.rows) + "x" + std::to_string(m.cols);
    if (!j.is_array() || j.size() != static_cast<std::size_t>(m.rows)) {
      throw TypeError(PathOf(f) + ": expected a " + shape + " matrix, got " + j.dump());
    }
    for (int r = 0; r < m.rows; ++r) {
      for (int c = 0; c < m.cols; ++c) {
        const json* element = &j[static_cast<std::size_t>(r)];
        if (m.cols > 1) {
          if (!element->is_array() || element->size() != static_cast<std::size_t>(m.cols)) {
            throw TypeError(PathOf(f) + ": expected a " + shape + " matrix, got " + j.dump());
          }
          element = &(*element)[static_cast<std::size_t>(c)];
        }
        ScalarFromJson(*element, m.scalar, bytes + (static_cast<std::size_t>(c) * m.rows + r) * size,
                       PathOf(f));
      }
    }
  }
  void VisitArray(const Feature& f, ArrayAccess& array) override {
    const json& j = Get(f);
    if (!j.is_array()) throw TypeError(PathOf(f) + ": expected an array, got " + j.dump());
    array.resize(j.size());
    for (std::size_t i = 0; i < j.size(); ++i) {
      JsonReader element(j[i], true, PathOf(f) + "[" + std::to_string(i) + "]");
      array.VisitElement(i, element, f);
    }
  }
  void VisitNumericArray(const Feature& f, NumericArray& array) override {
    const json& j = Get(f);
    const std::string path = PathOf(f);
    if (!j.is_object() || !j.contains("dtype") || !j.contains("shape") || !j.contains("data")) {
      throw TypeError(path + ": expected {dtype, shape, data}");
    }
    ScalarType dtype;
    if (!j["dtype"].is_string() || !ParseScalarType(j["dtype"].get<std::string>(), &dtype)) {
      throw TypeError(path + ": unknown dtype " + j["dtype"].dump());
    }
    const auto shape = j["shape"].get<std::vector<std::int64_t>>();
    const auto& data = j["data"];
    std::vector<std::uint8_t> bytes(data.size() * ScalarTypeSize(dtype));
    for (std::size_t i = 0; i < data.size(); ++i) {
      ScalarFromJson(data[i], dtype, bytes.data() + i * ScalarTypeSize(dtype), path);
    }
    try {
      array.Assign(dtype, shape, std::move(bytes));
    } catch (const TypeError& e) {
      throw TypeError(path + ": " + e.what());
    }
  }
  void VisitStruct(const Feature& f, StructAccess& value) override {
    const json& j = Get(f);
    if (!j.is_object()) throw TypeError(PathOf(f) + ": expected an object, got " + j.dump());
    JsonReader fields(j, false, PathOf(f));
    value.Accept(fields);
  }
  void VisitReference(const Feature& f, FsRef& ref) override {
    const json& j = Get(f);
    if (j.is_null()) {
      ref = FsRef{};
      return;
    }
    std::uint64_t id = 0;
    IntegerFromJson<std::uint64_t>(j, &id, PathOf(f));
    ref = FsRef{id};
  }

  bool Holds(const Feature& f) override { return single_ || source_.contains(std::string(f.name)); }

 private:
  const json& Get(const Feature& f) {
    if (single_) return source_;
    auto it = source_.find(std::string(f.name));
    if (it == source_.end()) throw TypeError(PathOf(f) + ": missing");
    return *it;
  }
  std::string PathOf(const Feature& f) const {
    return single_ ? path_ : path_ + "." + std::string(f.name);
  }
  const json& source_;
  bool single_;
  std::string path_;
};

}  // namespace

nlohmann::ordered_json ToJsonValue(StructAccess& value) {
  JsonWriter writer(false);
  value.Accept(writer);
  return std::move(writer.result());
}

void FromJsonValue(const nlohmann::ordered_json& json, StructAccess& value, const std::string& path) {
  if (!json.is_object()) throw TypeError(path + ": expected an object");
  JsonReader reader(json, false, path);
  value.Accept(reader);
}

}  // namespace percas::detail

namespace percas {

std::string FeaturesToJson(FeatureStructure& value) { return detail::ToJsonValue(value).dump(); }

void FeaturesFromJson(const std::string& json, FeatureStructure& value) {
  nlohmann::ordered_json parsed;
  try {
    parsed = nlohmann::ordered_json::parse(json);
  } catch (const nlohmann::ordered_json::exception& e) {
    throw TypeError(std::string(value.type_name()) + ": invalid JSON: " + e.what());
  }
  detail::FromJsonValue(parsed, value, std::string(value.type_name()));
}

}  // namespace percas
