#pragma once

#include <charconv>
#include <concepts>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "percas/annotator/parameter.h"
#include "percas/types/enum_names.h"

namespace percas {

// An algorithm's Options struct is the one declaration of its parameters:
// it lists them in a Serialize member template, which the framework walks to
// declare them (name, type, default, doc, range, choices) and to assign a
// pipeline's values, in the spirit of Drake's config structs:
//
//   struct ClusterOptions {
//     float tolerance = 0.015f;
//     Method method = Method::kFast;        // enum with PERCAS_ENUM_NAMES
//     ConvexityOptions convexity;
//
//     template <class V>
//     void Serialize(V& v) {
//       v.Param("tolerance", tolerance, "neighbour distance, metres").Range(0.001, 0.5);
//       v.Param("method", method, "which method");   // choices from the enum names
//       convexity.Serialize(v);                       // nested options, flattened
//     }
//     void Validate() const;   // optional: throws std::invalid_argument
//   };
//
// The adapter then declares `spec.Options(&Adapter::options_)`, and tests and
// benchmarks use the same struct with the same defaults.
// Algorithm headers need not include this file: Serialize is a template.

// Adds range and choices to a declaration; returned by the declaring visitor.
class ParamBuilder {
 public:
  explicit ParamBuilder(ParamDecl* decl) : decl_(decl) {}
  ParamBuilder& Range(double min, double max) {
    if (decl_) {
      decl_->min = min;
      decl_->max = max;
    }
    return *this;
  }
  ParamBuilder& Min(double min) {
    if (decl_) decl_->min = min;
    return *this;
  }
  ParamBuilder& Max(double max) {
    if (decl_) decl_->max = max;
    return *this;
  }
  ParamBuilder& OneOf(std::initializer_list<std::string> choices) {
    if (decl_) decl_->choices.assign(choices.begin(), choices.end());
    return *this;
  }

 private:
  ParamDecl* decl_;  // null when the visitor assigns rather than declares
};

namespace detail {

template <class T>
concept FloatList = std::is_same_v<T, std::vector<double>> || std::is_same_v<T, std::vector<float>>;

// A float default as the decimal a reader wrote (0.012, not 0.0120000001).
inline double ShortestDouble(float value) {
  char text[32];
  const auto end = std::to_chars(text, text + sizeof text, value).ptr;
  double out = value;
  std::from_chars(text, end, out);
  return out;
}

template <class T>
double DeclaredNumber(T value) {
  if constexpr (std::is_same_v<T, float>) {
    return ShortestDouble(value);
  } else {
    return static_cast<double>(value);
  }
}

template <class T>
constexpr bool kUnsupportedParam = false;

// Records the declaration of each field, with its current value as default.
class DeclaringVisitor {
 public:
  explicit DeclaringVisitor(std::vector<ParamDecl>* params) : params_(params) {}

  template <class T>
  ParamBuilder Param(std::string name, T& field, std::string doc) {
    ParamDecl decl;
    decl.name = std::move(name);
    decl.doc = std::move(doc);
    if constexpr (std::is_same_v<T, bool>) {
      decl.type = ParamType::kBool;
      decl.default_value = field;
    } else if constexpr (std::is_enum_v<T>) {
      static_assert(NamedEnum<T>, "enum parameters need PERCAS_ENUM_NAMES");
      decl.type = ParamType::kString;
      decl.default_value = std::string(EnumName(field));
      for (const auto name_view : PercasEnumNames(T{})) decl.choices.emplace_back(name_view);
    } else if constexpr (std::is_integral_v<T>) {
      decl.type = ParamType::kInt;
      decl.default_value = static_cast<std::int64_t>(field);
    } else if constexpr (std::is_floating_point_v<T>) {
      decl.type = ParamType::kDouble;
      decl.default_value = DeclaredNumber(field);
    } else if constexpr (std::is_same_v<T, std::string>) {
      decl.type = ParamType::kString;
      decl.default_value = field;
    } else if constexpr (FloatList<T>) {
      decl.type = ParamType::kDoubleList;
      std::vector<double> values;
      for (const auto v : field) values.push_back(DeclaredNumber(v));
      decl.default_value = std::move(values);
    } else if constexpr (std::is_same_v<T, std::vector<std::string>>) {
      decl.type = ParamType::kStringList;
      decl.default_value = field;
    } else {
      static_assert(kUnsupportedParam<T>, "unsupported parameter field type");
    }
    params_->push_back(std::move(decl));
    return ParamBuilder(&params_->back());
  }

 private:
  std::vector<ParamDecl>* params_;
};

// Assigns the values a pipeline gives (already type- and range-checked
// against the declarations) to the fields of one Options object.
class AssigningVisitor {
 public:
  explicit AssigningVisitor(const ParamValues& values) : values_(values) {}

  template <class T>
  ParamBuilder Param(std::string_view name, T& field, std::string_view /*doc*/) {
    const auto it = values_.find(name);
    if (it == values_.end()) return ParamBuilder(nullptr);
    const ParamValue& value = it->second;
    if constexpr (std::is_same_v<T, bool>) {
      field = std::get<bool>(value);
    } else if constexpr (std::is_enum_v<T>) {
      const auto& text = std::get<std::string>(value);
      const auto& names = PercasEnumNames(T{});
      for (std::size_t i = 0; i < names.size(); ++i) {
        if (names[i] == text) {
          field = static_cast<T>(i);
          return ParamBuilder(nullptr);
        }
      }
      throw std::invalid_argument("parameter '" + std::string(name) + "' is '" + text +
                                  "', not a name of its enum");
    } else if constexpr (std::is_integral_v<T>) {
      const std::int64_t v = std::get<std::int64_t>(value);
      if (!std::in_range<T>(v)) throw std::invalid_argument(OutOfType(name, std::to_string(v)));
      field = static_cast<T>(v);
    } else if constexpr (std::is_floating_point_v<T>) {
      const double v = std::get<double>(value);
      if (v < std::numeric_limits<T>::lowest() || v > std::numeric_limits<T>::max()) {
        throw std::invalid_argument(OutOfType(name, std::to_string(v)));
      }
      field = static_cast<T>(v);
    } else if constexpr (FloatList<T>) {
      const auto& v = std::get<std::vector<double>>(value);
      field = T(v.begin(), v.end());
    } else {
      field = std::get<T>(value);
    }
    return ParamBuilder(nullptr);
  }

 private:
  static std::string OutOfType(std::string_view name, const std::string& value) {
    return "parameter '" + std::string(name) + "' is " + value + ", more than its field can hold";
  }
  const ParamValues& values_;
};

template <class O>
concept SelfValidating = requires(const O& options) { options.Validate(); };

}  // namespace detail

// Declarations of an Options struct's parameters, defaults from O{}.
template <class O>
std::vector<ParamDecl> DeclareOptions() {
  std::vector<ParamDecl> params;
  O prototype{};
  detail::DeclaringVisitor visitor(&params);
  prototype.Serialize(visitor);
  return params;
}

// Assigns the given values to options and validates them (O::Validate, when
// declared); throws std::invalid_argument naming what is wrong.
template <class O>
void AssignOptions(const ParamValues& values, O& options) {
  detail::AssigningVisitor visitor(values);
  options.Serialize(visitor);
  if constexpr (detail::SelfValidating<O>) options.Validate();
}

}  // namespace percas
