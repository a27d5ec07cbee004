#include "percas/io/pcd_source.h"

#include <algorithm>
#include <filesystem>

#include "io/frame_stamp.h"
#include "percas/error.h"
#include "percas/io/natural_order.h"
#include "percas/io/pcd_io.h"

namespace percas {
namespace fs = std::filesystem;

PcdSource::PcdSource(const std::vector<std::string>& inputs) {
  if (inputs.empty()) throw IoError("pcd source: no input files or directories given");
  for (const auto& input : inputs) {
    std::error_code ec;
    if (fs::is_directory(input, ec)) {
      std::vector<std::string> found;
      for (const auto& entry : fs::directory_iterator(input, ec)) {
        if (entry.is_regular_file() && entry.path().extension() == ".pcd") {
          found.push_back(entry.path().string());
        }
      }
      if (found.empty()) throw IoError(input + ": the directory holds no .pcd files");
      std::sort(found.begin(), found.end(), [](const std::string& a, const std::string& b) {
        return NaturalLess(fs::path(a).filename().string(), fs::path(b).filename().string());
      });
      files_.insert(files_.end(), found.begin(), found.end());
      poses_ = ReadPosesBeside(input);
    } else if (fs::exists(input, ec)) {
      files_.push_back(input);
    } else {
      throw IoError(input + ": no such file or directory");
    }
  }
  if (poses_.size() == 0 && !files_.empty()) {
    poses_ = ReadPosesBeside(fs::path(files_.front()).parent_path().string());
  }
}

Cas PcdSource::Read(std::size_t index) const {
  const std::string& path = files_.at(index);
  Cas cas;
  cas.set_source(path);
  const std::string stem = fs::path(path).stem().string();
  cas.set_frame_id(stem);
  cas.set_stamp_ns(detail::StampFromStem(stem));
  cas.cloud() = ReadPcd(path);
  const PointCloud& cloud = *cas.cloud();
  if (cloud.organized() && cloud.has_colors()) {
    Image color(cloud.width(), cloud.height(), PixelFormat::kRgb8);
    std::memcpy(color.data(), cloud.colors().data(), color.byte_size());
    cas.color() = std::move(color);
  }
  cas.camera_to_world() = poses_.Find(stem, index);
  if (!cas.camera_to_world()) cas.camera_to_world() = FindViewpointFile(fs::path(path).parent_path().string(), stem);
  return cas;
}

}  // namespace percas
