#include "percas/io/image_io.h"

#include <cstdint>
#include <cstring>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "percas/error.h"

namespace percas {
namespace {

// Resource policy: the largest image read (64 Mpixel, 8192 x 8192).
constexpr std::uint64_t kMaxImagePixels = 64ull << 20;

// A PNG's IHDR announces its size; one claiming 100000 x 100000 pixels is
// refused before OpenCV allocates for it (or fails with its own assertion
// text). Other formats go to OpenCV, whose errors are wrapped.
void CheckImageHeader(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  unsigned char head[24] = {};
  if (!in.read(reinterpret_cast<char*>(head), sizeof head)) return;  // too short for a PNG: OpenCV says why
  static const unsigned char kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (std::memcmp(head, kPng, 8) != 0) return;
  const auto be32 = [&](int at) {
    return (std::uint32_t{head[at]} << 24) | (std::uint32_t{head[at + 1]} << 16) | (std::uint32_t{head[at + 2]} << 8) |
           std::uint32_t{head[at + 3]};
  };
  const std::uint64_t width = be32(16), height = be32(20);
  if (width == 0 || height == 0 || width * height > kMaxImagePixels) {
    throw IoError(path + ": the PNG header announces " + std::to_string(width) + " x " + std::to_string(height) +
                  " pixels (the limit is " + std::to_string(kMaxImagePixels) + " pixels)");
  }
}

cv::Mat Decode(const std::string& path, int flags, const char* what) {
  CheckImageHeader(path);
  try {
    return cv::imread(path, flags);
  } catch (const cv::Exception& e) {
    throw IoError(path + ": cannot decode the " + what + ": " + e.err);
  }
}

}  // namespace

Image ReadColorImage(const std::string& path) {
  const cv::Mat bgr = Decode(path, cv::IMREAD_COLOR, "colour image");
  if (bgr.empty()) throw IoError(path + ": cannot read or decode the colour image");
  Image image(bgr.cols, bgr.rows, PixelFormat::kRgb8);
  cv::Mat rgb(bgr.rows, bgr.cols, CV_8UC3, image.data());
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return image;
}

Image ReadDepthImage(const std::string& path) {
  const cv::Mat depth = Decode(path, cv::IMREAD_UNCHANGED | cv::IMREAD_ANYDEPTH, "depth image");
  if (depth.empty()) throw IoError(path + ": cannot read or decode the depth image");
  if (depth.type() != CV_16UC1) {
    throw IoError(path + ": a depth image must be 16-bit single-channel, this one has " +
                  std::to_string(depth.channels()) + " channel(s) of " +
                  std::to_string(depth.elemSize1() * 8) + " bits");
  }
  Image image(depth.cols, depth.rows, PixelFormat::kMono16);
  for (int y = 0; y < depth.rows; ++y) {
    std::memcpy(image.row<std::uint16_t>(y), depth.ptr<std::uint16_t>(y), image.row_bytes());
  }
  return image;
}

void WriteImage(const std::string& path, const Image& image) {
  bool ok = false;
  try {
    if (image.format() == PixelFormat::kRgb8) {
      const cv::Mat rgb(image.height(), image.width(), CV_8UC3, const_cast<std::uint8_t*>(image.data()));
      cv::Mat bgr;
      cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
      ok = cv::imwrite(path, bgr);
    } else if (image.format() == PixelFormat::kMono16) {
      const cv::Mat mono(image.height(), image.width(), CV_16UC1,
                         const_cast<std::uint8_t*>(image.data()));
      ok = cv::imwrite(path, mono);
    } else {
      throw IoError(path + ": cannot write " + std::string(PixelFormatName(image.format())) +
                    " images");
    }
  } catch (const cv::Exception& e) {
    throw IoError(path + ": cannot write the image: " + e.what());
  }
  if (!ok) throw IoError(path + ": cannot write the image");
}

}  // namespace percas
