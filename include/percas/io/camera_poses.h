#pragma once

#include <Eigen/Geometry>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace percas {

// Camera-to-world poses from a text file ('#' starts a comment) whose lines
// are either all
//   <stem> tx ty tz qx qy qz qw     (by frame stem), or all
//   tx ty tz qx qy qz qw            (the n-th line for the n-th frame in order,
//                                    as TUM-style and slambook recordings have).
// A missing file means no poses.
class CameraPoses {
 public:
  CameraPoses() = default;
  // Throws IoError naming the file and line of a malformed entry.
  static CameraPoses ReadIfPresent(const std::string& path);
  // The pose of the frame with this stem and position in the sequence.
  std::optional<Eigen::Isometry3d> Find(const std::string& stem, std::size_t index) const;
  std::size_t size() const noexcept { return poses_.size() + ordered_.size(); }

 private:
  std::map<std::string, Eigen::Isometry3d, std::less<>, 
           Eigen::aligned_allocator<std::pair<const std::string, Eigen::Isometry3d>>> poses_;
  std::vector<Eigen::Isometry3d, Eigen::aligned_allocator<Eigen::Isometry3d>> ordered_;
};

// Reads poses.txt, or else pose.txt, from a directory (none when neither exists).
CameraPoses ReadPosesBeside(const std::string& directory);

// A RoboSherlock viewpoint file: INI sections [translation] x y z and
// [rotation] x y z w, the camera's optical frame in the map frame.
// Throws IoError naming the file and the missing key.
Eigen::Isometry3d ReadViewpointFile(const std::string& path);

// The pose of one frame from a sidecar viewpoint file in `directory`:
// <stem>.vp or viewpoint_<stem>.vp; nullopt when there is none.
std::optional<Eigen::Isometry3d> FindViewpointFile(const std::string& directory, const std::string& stem);

}  // namespace percas
