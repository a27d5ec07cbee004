#include "percas/io/image_io.h"

#include <cstring>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "percas/error.h"

namespace percas {

Image ReadColorImage(const std::string& path) {
  const cv::Mat bgr = cv::imread(path, cv::IMREAD_COLOR);
  if (bgr.empty()) throw IoError(path + ": cannot read or decode the colour image");
  Image image(bgr.cols, bgr.rows, PixelFormat::kRgb8);
  cv::Mat rgb(bgr.rows, bgr.cols, CV_8UC3, image.data());
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return image;
}

Image ReadDepthImage(const std::string& path) {
  const cv::Mat depth = cv::imread(path, cv::IMREAD_UNCHANGED | cv::IMREAD_ANYDEPTH);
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
