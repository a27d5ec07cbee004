#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <optional>
#include <utility>

namespace percas::io_detail {

inline bool HasPngSignature(const std::uint8_t* data, std::size_t size) {
  static const std::uint8_t kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  return size >= 8 && std::memcmp(data, kPng, 8) == 0;
}

// The width and height a PNG's IHDR announces, or nullopt when the bytes
// do not start with a PNG signature and a whole IHDR. Read before OpenCV
// decodes anything, which takes any format at any announced size.
inline std::optional<std::pair<std::uint32_t, std::uint32_t>> PngSize(const std::uint8_t* data, std::size_t size) {
  if (size < 24 || !HasPngSignature(data, size)) return std::nullopt;
  const auto be32 = [&](std::size_t at) {
    return (std::uint32_t{data[at]} << 24) | (std::uint32_t{data[at + 1]} << 16) | (std::uint32_t{data[at + 2]} << 8) |
           std::uint32_t{data[at + 3]};
  };
  return std::pair{be32(16), be32(20)};
}

}  // namespace percas::io_detail
