#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>
#include <type_traits>

namespace percas {

// Element types of scalar features, matrices and numeric arrays. Stored data
// always records one of these, so no blob is ever kept without its dtype.
enum class ScalarType : std::uint8_t {
  kBool,
  kInt8,
  kUInt8,
  kInt16,
  kUInt16,
  kInt32,
  kUInt32,
  kInt64,
  kUInt64,
  kFloat32,
  kFloat64,
};

std::string_view ScalarTypeName(ScalarType type) noexcept;
std::size_t ScalarTypeSize(ScalarType type) noexcept;
// Parses the names ScalarTypeName returns; false when `name` is none of them.
bool ParseScalarType(std::string_view name, ScalarType* type) noexcept;

template <class T>
constexpr bool kIsScalarFeature =
    std::is_same_v<T, bool> || std::is_same_v<T, std::int8_t> || std::is_same_v<T, std::uint8_t> ||
    std::is_same_v<T, std::int16_t> || std::is_same_v<T, std::uint16_t> ||
    std::is_same_v<T, std::int32_t> || std::is_same_v<T, std::uint32_t> ||
    std::is_same_v<T, std::int64_t> || std::is_same_v<T, std::uint64_t> ||
    std::is_same_v<T, float> || std::is_same_v<T, double>;

template <class T>
constexpr ScalarType ScalarTypeOf() {
  static_assert(kIsScalarFeature<T>, "not a scalar feature type");
  if constexpr (std::is_same_v<T, bool>) return ScalarType::kBool;
  else if constexpr (std::is_same_v<T, std::int8_t>) return ScalarType::kInt8;
  else if constexpr (std::is_same_v<T, std::uint8_t>) return ScalarType::kUInt8;
  else if constexpr (std::is_same_v<T, std::int16_t>) return ScalarType::kInt16;
  else if constexpr (std::is_same_v<T, std::uint16_t>) return ScalarType::kUInt16;
  else if constexpr (std::is_same_v<T, std::int32_t>) return ScalarType::kInt32;
  else if constexpr (std::is_same_v<T, std::uint32_t>) return ScalarType::kUInt32;
  else if constexpr (std::is_same_v<T, std::int64_t>) return ScalarType::kInt64;
  else if constexpr (std::is_same_v<T, std::uint64_t>) return ScalarType::kUInt64;
  else if constexpr (std::is_same_v<T, float>) return ScalarType::kFloat32;
  else return ScalarType::kFloat64;
}

// Calls f(std::type_identity<T>{}) with the C++ type of `type`: the one
// place the eleven-way switch is written (JSON, BSON and array code use it).
template <class F>
decltype(auto) DispatchScalarType(ScalarType type, F&& f) {
  switch (type) {
    case ScalarType::kBool: return f(std::type_identity<bool>{});
    case ScalarType::kInt8: return f(std::type_identity<std::int8_t>{});
    case ScalarType::kUInt8: return f(std::type_identity<std::uint8_t>{});
    case ScalarType::kInt16: return f(std::type_identity<std::int16_t>{});
    case ScalarType::kUInt16: return f(std::type_identity<std::uint16_t>{});
    case ScalarType::kInt32: return f(std::type_identity<std::int32_t>{});
    case ScalarType::kUInt32: return f(std::type_identity<std::uint32_t>{});
    case ScalarType::kInt64: return f(std::type_identity<std::int64_t>{});
    case ScalarType::kUInt64: return f(std::type_identity<std::uint64_t>{});
    case ScalarType::kFloat32: return f(std::type_identity<float>{});
    case ScalarType::kFloat64: break;
  }
  return f(std::type_identity<double>{});
}

}  // namespace percas
