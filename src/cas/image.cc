#include "percas/cas/image.h"

namespace percas {

std::string_view PixelFormatName(PixelFormat format) noexcept {
  switch (format) {
    case PixelFormat::kRgb8: return "rgb8";
    case PixelFormat::kMono16: return "mono16";
    case PixelFormat::kMonoF32: return "monof32";
  }
  return "unknown";
}

int BytesPerPixel(PixelFormat format) noexcept {
  switch (format) {
    case PixelFormat::kRgb8: return 3;
    case PixelFormat::kMono16: return 2;
    case PixelFormat::kMonoF32: return 4;
  }
  return 1;
}

Image::Image(int width, int height, PixelFormat format)
    : width_(width), height_(height), format_(format) {
  bytes_.assign(row_bytes() * static_cast<std::size_t>(height), 0);
}

}  // namespace percas
