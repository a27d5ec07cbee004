#include "percas/io/image_io.h"

#include <cstdint>
#include <cstring>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "io/png_header.h"
#include "percas/error.h"

namespace percas {
namespace {

// Resource policy: the largest image read (64 Mpixel, 8192 x 8192).
constexpr std::uint64_t kMaxImagePixels = 64ull << 20;

// Frames are PNG, JPEG or PGM/PPM. OpenCV chooses its decoder by content,
// not by name, so a file named .png that holds a TIFF, EXR or JPEG 2000
// stream would reach decoders no recording uses (found by
// fuzz/rgbd_fuzz.cc): those are refused by their first bytes. A PNG's IHDR
// announces its size; one claiming 100000 x 100000 pixels is refused before
// OpenCV allocates for it (or fails with its own assertion text).
void CheckImageHeader(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return;  // OpenCV's empty result says it cannot be read
  unsigned char head[24] = {};
  in.read(reinterpret_cast<char*>(head), sizeof head);
  const auto got = static_cast<std::size_t>(in.gcount());
  const bool png = io_detail::HasPngSignature(head, got);
  const bool jpeg = got >= 3 && head[0] == 0xff && head[1] == 0xd8 && head[2] == 0xff;
  const bool pnm = got >= 2 && head[0] == 'P' && (head[1] == '2' || head[1] == '3' || head[1] == '5' || head[1] == '6');
  if (!png && !jpeg && !pnm) {
    throw IoError(path + ": not a PNG, JPEG or PGM/PPM image (frames are read in those formats only)");
  }
  if (!png) return;
  const auto size = io_detail::PngSize(head, got);
  if (!size) throw IoError(path + ": truncated PNG (no complete IHDR chunk)");
  const std::uint64_t width = size->first, height = size->second;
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
