#include "percas/io/pcd_source.h"

#include <algorithm>
#include <filesystem>

#include "io/frame_stamp.h"
#include "percas/error.h"
#include "percas/io/frame_source.h"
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
      if (found.empty()) {
        throw IoError(input + ": the directory holds no .pcd files" +
                      (LooksLikeRgbdDirectory(input)
                           ? std::string("; it is laid out as an rgbd directory (rgb/ and depth/): use an rgbd "
                                         "pipeline, or leave source.type out so that the input decides")
                           : std::string()));
      }
      std::sort(found.begin(), found.end(), [](const std::string& a, const std::string& b) {
        return NaturalLess(fs::path(a).filename().string(), fs::path(b).filename().string());
      });
      const std::size_t poses = PosesOf(input);
      for (std::size_t k = 0; k < found.size(); ++k) frames_.push_back({found[k], poses, k});
    } else if (fs::exists(input, ec)) {
      // A single file: only stem-keyed poses of its directory can name it.
      frames_.push_back({input, PosesOf(fs::path(input).parent_path().string()), static_cast<std::size_t>(-1)});
    } else {
      throw IoError(input + ": no such file or directory");
    }
  }
}

std::size_t PcdSource::PosesOf(const std::string& directory) {
  const std::string key = fs::path(directory.empty() ? "." : directory).lexically_normal().string();
  for (std::size_t k = 0; k < pose_dirs_.size(); ++k) {
    if (pose_dirs_[k] == key) return k;
  }
  pose_dirs_.push_back(key);
  pose_sets_.push_back(ReadPosesBeside(key));
  return pose_sets_.size() - 1;
}

Cas PcdSource::Read(std::size_t index) const {
  const Frame& frame = frames_.at(index);
  const std::string& path = frame.path;
  Cas cas;
  cas.set_source(path);
  const std::string stem = fs::path(path).stem().string();
  cas.set_frame_id(stem);
  cas.set_stamp_ns(detail::StampFromStem(stem));
  std::optional<Eigen::Isometry3d> viewpoint;
  cas.cloud() = ReadPcd(path, &viewpoint);
  const PointCloud& cloud = *cas.cloud();
  if (cloud.organized() && cloud.has_colors()) {
    Image color(cloud.width(), cloud.height(), PixelFormat::kRgb8);
    std::memcpy(color.data(), cloud.colors().data(), color.byte_size());
    cas.color() = std::move(color);
  }
  cas.camera_to_world() = pose_sets_[frame.poses].Find(stem, frame.index_in_dir);
  if (!cas.camera_to_world()) cas.camera_to_world() = FindViewpointFile(fs::path(path).parent_path().string(), stem);
  if (!cas.camera_to_world()) {
    // PCL's VIEWPOINT: the sensor's pose in the frame the points are given
    // in. The CAS keeps points in the sensor's frame and the pose beside.
    // A viewpoint that puts most points behind the sensor cannot be where
    // they were seen from (PCL's own table_scene_mug_stereo_textured.pcd
    // says 180° about x for a cloud already in its camera's frame): it is
    // ignored, with a warning, and the points stay as they are.
    if (viewpoint) {
      PointCloud& points = *cas.cloud();
      const Eigen::Isometry3f to_sensor = viewpoint->inverse().cast<float>();
      std::size_t valid = 0, behind = 0;
      for (const auto& p : points.positions()) {
        if (!PointCloud::IsValid(p)) continue;
        ++valid;
        behind += (to_sensor * p).z() < 0.f;
      }
      if (2 * behind > valid) {
        cas.AddWarning(path + ": its VIEWPOINT would put " + std::to_string(100 * behind / valid) +
                       " % of the points behind the sensor; ignored (no camera pose, points as in the file)");
      } else {
        for (auto& p : points.positions()) {
          if (PointCloud::IsValid(p)) p = to_sensor * p;
        }
        if (points.has_normals()) {
          for (auto& n : points.normals()) {
            if (n.allFinite()) n = to_sensor.linear() * n;
          }
        }
        cas.camera_to_world() = *viewpoint;
      }
    }
  }
  return cas;
}

}  // namespace percas
