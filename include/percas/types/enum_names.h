#pragma once

#include <string_view>
#include <vector>

// Declares the symbolic names of an enum so that it can be a feature. Use it
// in the enum's own namespace, right after the enum; the names are the value
// domain that serializers store and `percas describe` prints:
//
//   enum class Shape { kBox, kCylinder };
//   PERCAS_ENUM_NAMES(Shape, "box", "cylinder")
//
// The n-th name belongs to the enum value with underlying value n.
#define PERCAS_ENUM_NAMES(Enum, ...)                                          \
  [[maybe_unused]] inline const std::vector<std::string_view>& PercasEnumNames( \
      Enum) {                                                                  \
    static const std::vector<std::string_view> names{__VA_ARGS__};             \
    return names;                                                              \
  }

namespace percas {

template <class E>
concept NamedEnum = std::is_enum_v<E> && requires(E e) {
  { PercasEnumNames(e) } -> std::convertible_to<const std::vector<std::string_view>&>;
};

template <NamedEnum E>
std::string_view EnumName(E value) {
  const auto& names = PercasEnumNames(E{});
  const auto index = static_cast<std::size_t>(value);
  return index < names.size() ? names[index] : std::string_view("<invalid>");
}

}  // namespace percas
