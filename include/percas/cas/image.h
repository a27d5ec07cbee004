#pragma once

#include <cstdint>
#include <string_view>
#include <vector>

namespace percas {

enum class PixelFormat : std::uint8_t {
  kRgb8,     // 3 × uint8, R G B
  kMono16,   // 1 × uint16 (depth in sensor units, see CameraIntrinsics::depth_scale)
  kMonoF32,  // 1 × float
};

std::string_view PixelFormatName(PixelFormat format) noexcept;
int BytesPerPixel(PixelFormat format) noexcept;

// A dense row-major image owned by the CAS. Kept free of OpenCV so that the
// public headers stay light; annotators wrap data() in a cv::Mat without copy.
class Image {
 public:
  Image() = default;
  Image(int width, int height, PixelFormat format);

  int width() const noexcept { return width_; }
  int height() const noexcept { return height_; }
  PixelFormat format() const noexcept { return format_; }
  bool empty() const noexcept { return width_ == 0 || height_ == 0; }
  std::size_t row_bytes() const noexcept {
    return static_cast<std::size_t>(width_) * static_cast<std::size_t>(BytesPerPixel(format_));
  }

  std::uint8_t* data() noexcept { return bytes_.data(); }
  const std::uint8_t* data() const noexcept { return bytes_.data(); }
  std::size_t byte_size() const noexcept { return bytes_.size(); }

  template <class T>
  T* row(int y) noexcept {
    return reinterpret_cast<T*>(bytes_.data() + static_cast<std::size_t>(y) * row_bytes());
  }
  template <class T>
  const T* row(int y) const noexcept {
    return reinterpret_cast<const T*>(bytes_.data() + static_cast<std::size_t>(y) * row_bytes());
  }

 private:
  int width_ = 0;
  int height_ = 0;
  PixelFormat format_ = PixelFormat::kRgb8;
  std::vector<std::uint8_t> bytes_;
};

}  // namespace percas
