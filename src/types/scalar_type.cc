#include "percas/types/scalar_type.h"

#include <array>
#include <utility>

namespace percas {
namespace {

constexpr std::array<std::pair<std::string_view, std::size_t>, 11> kScalarTypes{{
    {"bool", 1},
    {"int8", 1},
    {"uint8", 1},
    {"int16", 2},
    {"uint16", 2},
    {"int32", 4},
    {"uint32", 4},
    {"int64", 8},
    {"uint64", 8},
    {"float32", 4},
    {"float64", 8},
}};

}  // namespace

std::string_view ScalarTypeName(ScalarType type) noexcept {
  return kScalarTypes[static_cast<std::size_t>(type)].first;
}

std::size_t ScalarTypeSize(ScalarType type) noexcept {
  return kScalarTypes[static_cast<std::size_t>(type)].second;
}

bool ParseScalarType(std::string_view name, ScalarType* type) noexcept {
  for (std::size_t i = 0; i < kScalarTypes.size(); ++i) {
    if (kScalarTypes[i].first == name) {
      *type = static_cast<ScalarType>(i);
      return true;
    }
  }
  return false;
}

}  // namespace percas
