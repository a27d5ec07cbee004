#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace percas {

// The value kinds a parameter can have. Each parameter declares exactly one;
// YAML text is converted by that declaration, never guessed.
enum class ParamType { kBool, kInt, kDouble, kString, kDoubleList, kStringList };
std::string_view ParamTypeName(ParamType type) noexcept;

using ParamValue =
    std::variant<bool, std::int64_t, double, std::string, std::vector<double>, std::vector<std::string>>;

// Renders a value as YAML flow text ("0.5", "[1, 2]", "fast").
std::string FormatParamValue(const ParamValue& value);

// One declared parameter of an annotator.
struct ParamDecl {
  std::string name;
  ParamType type = ParamType::kDouble;
  ParamValue default_value;
  std::string doc;
  std::optional<double> min;  // inclusive; numbers and each list element
  std::optional<double> max;  // inclusive
  std::vector<std::string> choices;  // allowed strings, when non-empty
};

// Parameter values by name, already converted and checked.
using ParamValues = std::map<std::string, ParamValue, std::less<>>;

// Checks one value against its declaration; returns an empty string when it
// is fine, else the reason ("is 2.5, above the maximum 1").
std::string CheckParamValue(const ParamDecl& decl, const ParamValue& value);

}  // namespace percas
