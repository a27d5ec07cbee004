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

}  // namespace percas
