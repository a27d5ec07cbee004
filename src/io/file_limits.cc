#include "percas/io/file_limits.h"

#include <cstdio>
#include <filesystem>
#include <system_error>

#include "percas/error.h"

namespace percas {

std::string ByteSize(std::uint64_t bytes) {
  char text[32];
  if (bytes >= (std::uint64_t{1} << 30) && bytes % (std::uint64_t{1} << 30) == 0) {
    std::snprintf(text, sizeof text, "%llu GiB", static_cast<unsigned long long>(bytes >> 30));
  } else if (bytes >= (std::uint64_t{1} << 20) && bytes % (std::uint64_t{1} << 20) == 0) {
    std::snprintf(text, sizeof text, "%llu MiB", static_cast<unsigned long long>(bytes >> 20));
  } else if (bytes >= 1'000'000'000) {
    std::snprintf(text, sizeof text, "%.1f GB", static_cast<double>(bytes) / 1e9);
  } else if (bytes >= 1'000'000) {
    std::snprintf(text, sizeof text, "%.1f MB", static_cast<double>(bytes) / 1e6);
  } else {
    std::snprintf(text, sizeof text, "%llu bytes", static_cast<unsigned long long>(bytes));
  }
  return text;
}

void RequireFileAtMost(const std::string& path, std::uint64_t limit, const std::string& what) {
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) return;  // not a regular file or not there: opening it says so
  if (size > limit) {
    throw IoError(path + ": a " + ByteSize(size) + " " + what + " exceeds the " + ByteSize(limit) + " limit");
  }
}

}  // namespace percas
