#include "percas/io/camera_poses.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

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
  int layout = 0;  // 8 fields (stem-keyed) or 7 (ordered), fixed by the first entry
  while (std::getline(in, line)) {
    ++number;
    if (const auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    std::istringstream fields(line);
    std::vector<std::string> tokens;
    for (std::string t; fields >> t;) tokens.push_back(t);
    if (tokens.empty()) continue;
    if (layout == 0) layout = static_cast<int>(tokens.size());
    const std::string where = path + ":" + std::to_string(number);
    if ((layout != 7 && layout != 8) || static_cast<int>(tokens.size()) != layout) {
      throw IoError(where + ": expected '<stem> tx ty tz qx qy qz qw' or 'tx ty tz qx qy qz qw' "
                    "on every line");
    }
    const std::size_t first = layout == 8 ? 1 : 0;
    double v[7];
    for (std::size_t k = 0; k < 7; ++k) {
      char* end = nullptr;
      v[k] = std::strtod(tokens[first + k].c_str(), &end);
      if (end == tokens[first + k].c_str() || *end != '\0') {
        throw IoError(where + ": '" + tokens[first + k] + "' is not a number");
      }
      if (!std::isfinite(v[k])) throw IoError(where + ": '" + tokens[first + k] + "' is not a finite number");
    }
    Eigen::Quaterniond rotation(v[6], v[3], v[4], v[5]);
    const double norm = rotation.norm();
    if (!(norm > 0.9 && norm < 1.1)) {
      throw IoError(where + ": the quaternion is not unit length (|q| = " + std::to_string(norm) + ")");
    }
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = rotation.normalized().toRotationMatrix();
    pose.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
    if (layout == 8) {
      poses.poses_[tokens[0]] = pose;
    } else {
      poses.ordered_.push_back(pose);
    }
  }
  return poses;
}

std::optional<Eigen::Isometry3d> CameraPoses::Find(const std::string& stem, std::size_t index) const {
  if (auto it = poses_.find(stem); it != poses_.end()) return it->second;
  if (index < ordered_.size()) return ordered_[index];
  return std::nullopt;
}

Eigen::Isometry3d ReadViewpointFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw IoError(path + ": cannot open the viewpoint file");
  std::map<std::string, double> values;  // "section.key"
  std::string line, section;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.size() > 2 && line.front() == '[' && line.back() == ']') {
      section = line.substr(1, line.size() - 2);
      continue;
    }
    const auto eq = line.find('=');
    if (eq == std::string::npos || (section != "translation" && section != "rotation")) continue;
    char* end = nullptr;
    const std::string value = line.substr(eq + 1);
    const double v = std::strtod(value.c_str(), &end);
    if (end == value.c_str()) throw IoError(path + ": [" + section + "] " + line.substr(0, eq) + " is not a number");
    values[section + "." + line.substr(0, eq)] = v;
  }
  auto get = [&](const char* key) {
    auto it = values.find(key);
    if (it == values.end()) throw IoError(path + ": missing " + std::string(key));
    return it->second;
  };
  const Eigen::Quaterniond q(get("rotation.w"), get("rotation.x"), get("rotation.y"), get("rotation.z"));
  if (!(q.norm() > 0.9 && q.norm() < 1.1)) {
    throw IoError(path + ": the rotation is not a unit quaternion (|q| = " + std::to_string(q.norm()) + ")");
  }
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = q.normalized().toRotationMatrix();
  pose.translation() = Eigen::Vector3d(get("translation.x"), get("translation.y"), get("translation.z"));
  return pose;
}

std::optional<Eigen::Isometry3d> FindViewpointFile(const std::string& directory, const std::string& stem) {
  const std::filesystem::path dir(directory);
  std::error_code ec;
  for (const std::string& name : {stem + ".vp", "viewpoint_" + stem + ".vp"}) {
    if (std::filesystem::exists(dir / name, ec)) return ReadViewpointFile((dir / name).string());
  }
  return std::nullopt;
}

CameraPoses ReadPosesBeside(const std::string& directory) {
  const std::filesystem::path dir(directory);
  std::error_code ec;
  for (const char* name : {"poses.txt", "pose.txt"}) {
    if (std::filesystem::exists(dir / name, ec)) return CameraPoses::ReadIfPresent((dir / name).string());
  }
  return CameraPoses();
}

}  // namespace percas
