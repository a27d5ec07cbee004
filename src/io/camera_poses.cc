#include "percas/io/camera_poses.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include "percas/error.h"

namespace percas {

CameraPoses CameraPoses::ReadIfPresent(const std::string& path) {
  CameraPoses poses;
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return poses;
  std::ifstream in(path);
  if (!in) throw IoError(path + ": cannot open");
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (const auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    std::istringstream fields(line);
    std::string stem;
    if (!(fields >> stem)) continue;
    double t[3], q[4];
    if (!(fields >> t[0] >> t[1] >> t[2] >> q[0] >> q[1] >> q[2] >> q[3])) {
      throw IoError(path + ":" + std::to_string(number) +
                    ": expected '<stem> tx ty tz qx qy qz qw'");
    }
    Eigen::Quaterniond rotation(q[3], q[0], q[1], q[2]);
    const double norm = rotation.norm();
    if (!(norm > 0.9 && norm < 1.1)) {
      throw IoError(path + ":" + std::to_string(number) + ": quaternion of '" + stem +
                    "' is not unit length (|q| = " + std::to_string(norm) + ")");
    }
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = rotation.normalized().toRotationMatrix();
    pose.translation() = Eigen::Vector3d(t[0], t[1], t[2]);
    poses.poses_[stem] = pose;
  }
  return poses;
}

std::optional<Eigen::Isometry3d> CameraPoses::Find(const std::string& stem) const {
  auto it = poses_.find(stem);
  if (it == poses_.end()) return std::nullopt;
  return it->second;
}

}  // namespace percas
