#include "percas/annotator/parameter.h"

#include <cmath>
#include <sstream>

namespace percas {
namespace {

std::string FormatNumber(double v) {
  std::ostringstream out;
  out.precision(15);
  out << v;
  return out.str();
}

std::string CheckNumber(const ParamDecl& decl, double v) {
  if (!std::isfinite(v)) return "is " + FormatNumber(v) + ", not a finite number";
  if (decl.min && v < *decl.min) {
    return "is " + FormatNumber(v) + ", below the minimum " + FormatNumber(*decl.min);
  }
  if (decl.max && v > *decl.max) {
    return "is " + FormatNumber(v) + ", above the maximum " + FormatNumber(*decl.max);
  }
  return {};
}

std::string CheckChoice(const ParamDecl& decl, const std::string& v) {
  if (decl.choices.empty()) return {};
  for (const auto& c : decl.choices) {
    if (c == v) return {};
  }
  std::string list;
  for (const auto& c : decl.choices) list += (list.empty() ? "" : ", ") + c;
  return "is '" + v + "', not one of: " + list;
}

}  // namespace

std::string_view ParamTypeName(ParamType type) noexcept {
  switch (type) {
    case ParamType::kBool: return "bool";
    case ParamType::kInt: return "int";
    case ParamType::kDouble: return "double";
    case ParamType::kString: return "string";
    case ParamType::kDoubleList: return "list of double";
    case ParamType::kStringList: return "list of string";
  }
  return "unknown";
}

std::string FormatParamValue(const ParamValue& value) {
  struct Formatter {
    std::string operator()(bool v) const { return v ? "true" : "false"; }
    std::string operator()(std::int64_t v) const { return std::to_string(v); }
    std::string operator()(double v) const { return FormatNumber(v); }
    std::string operator()(const std::string& v) const { return v.empty() ? "\"\"" : v; }
    std::string operator()(const std::vector<double>& v) const {
      std::string out = "[";
      for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + FormatNumber(v[i]);
      return out + "]";
    }
    std::string operator()(const std::vector<std::string>& v) const {
      std::string out = "[";
      for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + v[i];
      return out + "]";
    }
  };
  return std::visit(Formatter{}, value);
}

std::string CheckParamValue(const ParamDecl& decl, const ParamValue& value) {
  switch (decl.type) {
    case ParamType::kBool: return {};
    case ParamType::kInt: return CheckNumber(decl, static_cast<double>(std::get<std::int64_t>(value)));
    case ParamType::kDouble: return CheckNumber(decl, std::get<double>(value));
    case ParamType::kString: return CheckChoice(decl, std::get<std::string>(value));
    case ParamType::kDoubleList: {
      const auto& list = std::get<std::vector<double>>(value);
      for (std::size_t i = 0; i < list.size(); ++i) {
        auto why = CheckNumber(decl, list[i]);
        if (!why.empty()) return "element " + std::to_string(i) + " " + why;
      }
      return {};
    }
    case ParamType::kStringList: {
      const auto& list = std::get<std::vector<std::string>>(value);
      for (std::size_t i = 0; i < list.size(); ++i) {
        auto why = CheckChoice(decl, list[i]);
        if (!why.empty()) return "element " + std::to_string(i) + " " + why;
      }
      return {};
    }
  }
  return {};
}

}  // namespace percas
