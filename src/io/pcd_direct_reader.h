#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "percas/cas/point_cloud.h"

namespace percas::pcd_detail {

// Reads binary and binary_compressed PCD files whose fields all have count
// 1 (what sensors and PCL's writers produce), giving the same cloud as the
// PCL path of ReadPcd. nullopt for any other layout, or a header or data it
// does not take: the PCL path then reads the file or names what is wrong.
// Throws IoError only for compressed data that does not unpack.
std::optional<PointCloud> ReadPcdDirect(const std::string& path, std::uintmax_t file_size);

// LZF (liblzf's format, as PCL writes binary_compressed data). False when
// the input is corrupt or does not fill the output exactly; never reads or
// writes out of bounds.
bool LzfDecompress(const std::uint8_t* in, std::size_t in_size, std::uint8_t* out, std::size_t out_size);

}  // namespace percas::pcd_detail
