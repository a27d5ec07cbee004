#pragma once

#include <cstdint>
#include <string>

namespace percas {

// Inputs that announce no size are bounded by their file's size
// (docs/reliability.md, "Resource policy"): what reading them holds in
// memory grows with the file (an OBJ mesh about 6 bytes per byte read).
inline constexpr std::uint64_t kMaxObjFileBytes = std::uint64_t{256} << 20;       // 256 MiB
inline constexpr std::uint64_t kMaxModelLibraryBytes = std::uint64_t{1} << 30;    // 1 GiB
// One BSON document of a memory dump (a scene with its cloud, an object):
// a VGA scene is 2-10 MB; a cloud at the PCD point limit about 0.9 GB.
inline constexpr std::uint64_t kMaxDocumentBytes = std::uint64_t{1} << 30;        // 1 GiB

// Throws IoError naming `path`, its size and the limit when the file is
// larger than `limit` bytes; `what` names the kind ("OBJ mesh").
void RequireFileAtMost(const std::string& path, std::uint64_t limit, const std::string& what);

// "256 MiB", "1 GiB", "3.1 GB": sizes in messages.
std::string ByteSize(std::uint64_t bytes);

}  // namespace percas
