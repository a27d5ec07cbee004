#pragma once

#include <cstdint>
#include <cstdio>
#include <ctime>
#include <string>

namespace percas::cli {

// "2026-12-22T05:41:24.123Z": a time in ns since the epoch, as the CLI and
// the memory browser print it.
inline std::string UtcTime(std::int64_t ns) {
  const std::time_t seconds = static_cast<std::time_t>(ns / 1000000000);
  std::tm utc{};
  gmtime_r(&seconds, &utc);
  char text[64];
  const std::size_t n = std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%S", &utc);
  std::snprintf(text + n, sizeof text - n, ".%03dZ", static_cast<int>((ns / 1000000) % 1000));
  return text;
}

}  // namespace percas::cli
