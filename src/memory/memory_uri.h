#pragma once

// Internal: how a memory URI names its store, for OpenMemory, the replay
// source, the recorder's writer defaults and the pipeline validator alike.

#include <string>
#include <string_view>

namespace percas {

inline bool IsMongoUri(std::string_view uri) noexcept {
  return uri.starts_with("mongodb://") || uri.starts_with("mongodb+srv://");
}

// The scheme of a URI that names no store ("ftp" of ftp://...), or "" for
// sqlite:PATH, a plain path or a MongoDB URI.
inline std::string UnknownMemoryScheme(const std::string& uri) {
  if (IsMongoUri(uri)) return {};
  const auto scheme = uri.find("://");
  return scheme == std::string::npos ? std::string() : uri.substr(0, scheme);
}

}  // namespace percas
