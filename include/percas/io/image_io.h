#pragma once

#include <string>

#include "percas/cas/image.h"

namespace percas {

// Reads a colour image (any format OpenCV decodes) as RGB8.
Image ReadColorImage(const std::string& path);
// Reads a 16-bit single-channel depth image (PNG or PGM), unchanged.
Image ReadDepthImage(const std::string& path);
// Writes RGB8 or Mono16 images; the format follows the file extension.
void WriteImage(const std::string& path, const Image& image);

}  // namespace percas
