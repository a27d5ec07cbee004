#pragma once

#include <Eigen/Geometry>
#include <map>
#include <optional>
#include <string>

namespace percas {

// Camera-to-world poses by frame stem, from a poses.txt whose lines are
//   <stem> tx ty tz qx qy qz qw
// ('#' starts a comment). A missing file means no poses.
class CameraPoses {
 public:
  CameraPoses() = default;
  // Throws IoError naming the file and line of a malformed entry.
  static CameraPoses ReadIfPresent(const std::string& path);
  std::optional<Eigen::Isometry3d> Find(const std::string& stem) const;
  std::size_t size() const noexcept { return poses_.size(); }

 private:
  std::map<std::string, Eigen::Isometry3d, std::less<>, 
           Eigen::aligned_allocator<std::pair<const std::string, Eigen::Isometry3d>>> poses_;
};

}  // namespace percas
