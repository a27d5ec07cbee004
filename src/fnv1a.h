#pragma once

#include <cstdint>
#include <string_view>

namespace percas::detail {

inline constexpr std::uint64_t kFnv1aOffsetBasis = 14695981039346656037ULL;

// FNV-1a over `text` from `basis`: stable across runs, platforms and
// versions, so that what it keys (job ids, overlay colours) stays put.
inline std::uint64_t Fnv1a(std::string_view text, std::uint64_t basis = kFnv1aOffsetBasis) {
  std::uint64_t h = basis;
  for (const unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  return h;
}

}  // namespace percas::detail
