#include "percas/io/rgbd_source.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>

#include "io/frame_stamp.h"
#include "percas/cas/depth_cloud.h"
#include "percas/error.h"
#include "percas/io/image_io.h"
#include "percas/io/natural_order.h"

namespace percas {
namespace fs = std::filesystem;
namespace {

std::map<std::string, std::string> ImagesByStem(const fs::path& dir,
                                                std::initializer_list<const char*> extensions) {
  std::map<std::string, std::string> out;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (!entry.is_regular_file()) continue;
    const auto ext = entry.path().extension().string();
    if (std::find_if(extensions.begin(), extensions.end(),
                     [&](const char* e) { return ext == e; }) != extensions.end()) {
      out[entry.path().stem().string()] = entry.path().string();
    }
  }
  return out;
}

}  // namespace

CameraIntrinsics ReadCameraYaml(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw IoError(path + ": cannot open the camera file; an rgbd directory needs camera.yaml with width, height, "
                         "fx, fy, cx, cy (pixels) and optionally depth_scale (metres per depth unit, default "
                         "0.001)");
  } catch (const YAML::Exception& e) {
    throw IoError(path + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  if (!root.IsMap()) throw IoError(path + ": expected a mapping with width height fx fy cx cy");
  static const char* kKeys[] = {"width", "height", "fx", "fy", "cx", "cy", "depth_scale"};
  std::set<std::string> seen;
  for (const auto& kv : root) {
    if (!kv.first.IsScalar()) {
      throw IoError(path + ":" + std::to_string(kv.first.Mark().line + 1) + ": a key must be a name");
    }
    const auto key = kv.first.as<std::string>();
    if (!seen.insert(key).second) {
      throw IoError(path + ":" + std::to_string(kv.first.Mark().line + 1) + ": key '" + key + "' is given twice");
    }
    if (std::find_if(std::begin(kKeys), std::end(kKeys), [&](const char* k) { return key == k; }) ==
        std::end(kKeys)) {
      throw IoError(path + ":" + std::to_string(kv.first.Mark().line + 1) + ": unknown key '" + key +
                    "' (allowed: width height fx fy cx cy depth_scale)");
    }
  }
  auto number = [&](const char* key, bool required, double fallback) {
    const auto node = root[key];
    if (!node) {
      if (required) throw IoError(path + ": missing key '" + key + "'");
      return fallback;
    }
    try {
      const double v = node.as<double>();
      if (!(std::isfinite(v) && v > 0)) throw IoError("");
      return v;
    } catch (const std::exception&) {
      throw IoError(path + ":" + std::to_string(node.Mark().line + 1) + ": '" + key +
                    "' must be a positive number, got '" + (node.IsScalar() ? node.Scalar() : "?") +
                    "'");
    }
  };
  CameraIntrinsics k;
  // Image sizes are whole pixels: 640.7 is a typo, not 640; 1e10 is no camera.
  auto pixels = [&](const char* key) {
    const double v = number(key, true, 0);
    if (v != std::floor(v) || v > 65535) {
      throw IoError(path + ":" + std::to_string(root[key].Mark().line + 1) + ": '" + key +
                    "' must be a whole number of pixels up to 65535, got '" + root[key].Scalar() + "'");
    }
    return static_cast<int>(v);
  };
  k.width = pixels("width");
  k.height = pixels("height");
  k.fx = number("fx", true, 0);
  k.fy = number("fy", true, 0);
  k.cx = number("cx", true, 0);
  k.cy = number("cy", true, 0);
  k.depth_scale = number("depth_scale", false, 0.001);
  return k;
}

RgbdSource::RgbdSource(const std::string& directory) : directory_(directory) {
  const fs::path dir(directory);
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    if (fs::is_regular_file(dir, ec)) {
      throw IoError(directory + ": a file, but an rgbd source reads a directory (rgb/, depth/, camera.yaml)" +
                    std::string(dir.extension() == ".pcd" ? "; for .pcd files use a pcd pipeline, or leave "
                                                            "source.type out so that the input decides"
                                                          : ""));
    }
    throw IoError(directory + ": no such directory");
  }
  intrinsics_ = ReadCameraYaml((dir / "camera.yaml").string());
  poses_ = ReadPosesBeside(directory);

  // Layouts: rgb/ (or color/) beside depth/, or rgb_<stem> and depth_<stem>
  // files in the directory itself.
  std::map<std::string, std::string> colors, depths;
  fs::path color_dir;
  for (const char* name : {"rgb", "color"}) {
    if (fs::is_directory(dir / name, ec)) {
      color_dir = dir / name;
      break;
    }
  }
  if (!color_dir.empty() && fs::is_directory(dir / "depth", ec)) {
    colors = ImagesByStem(color_dir, {".png", ".jpg", ".jpeg"});
    depths = ImagesByStem(dir / "depth", {".png", ".pgm"});
  } else {
    for (auto& [stem, path] : ImagesByStem(dir, {".png", ".jpg", ".jpeg", ".pgm"})) {
      if (stem.rfind("rgb_", 0) == 0) colors[stem.substr(4)] = path;
      if (stem.rfind("depth_", 0) == 0) depths[stem.substr(6)] = path;
    }
    if (colors.empty() && depths.empty()) {
      throw IoError(directory + ": an rgbd source needs rgb/ (or color/) and depth/ subdirectories, "
                    "or rgb_<stem>.png and depth_<stem>.png files");
    }
    color_dir = dir;
  }
  std::vector<std::string> stems;
  for (const auto& [stem, path] : colors) stems.push_back(stem);
  for (const auto& [stem, path] : depths) {
    if (!colors.count(stem)) stems.push_back(stem);
  }
  if (stems.empty()) throw IoError(directory + ": the colour and depth folders hold no images");
  std::sort(stems.begin(), stems.end(),
            [](const std::string& a, const std::string& b) { return NaturalLess(a, b); });
  for (const auto& stem : stems) {
    // Unpaired images stay in the sequence so that reading them reports
    // which partner is missing.
    auto c = colors.find(stem);
    auto d = depths.find(stem);
    frames_.push_back({stem, c != colors.end() ? c->second : "<colour image for " + stem + ">",
                       d != depths.end() ? d->second : "<depth image for " + stem + ">"});
  }
}

Cas RgbdSource::Read(std::size_t index) const {
  const FramePaths& paths = frames_.at(index);
  std::error_code ec;
  if (!fs::exists(paths.color, ec)) {
    throw IoError(paths.depth + ": no colour image with the stem '" + paths.stem + "'");
  }
  if (!fs::exists(paths.depth, ec)) {
    throw IoError(paths.color + ": no depth image with the stem '" + paths.stem + "'");
  }
  Image color = ReadColorImage(paths.color);
  Image depth = ReadDepthImage(paths.depth);
  const auto& k = intrinsics_;
  for (const auto* image : {&color, &depth}) {
    if (image->width() != k.width || image->height() != k.height) {
      throw IoError((image == &color ? paths.color : paths.depth) + ": image is " +
                    std::to_string(image->width()) + "x" + std::to_string(image->height()) +
                    " but camera.yaml says " + std::to_string(k.width) + "x" + std::to_string(k.height));
    }
  }

  PointCloud cloud = CloudFromDepth(depth, k);
  ColorsFromImage(color, cloud.colors());

  Cas cas;
  cas.set_source(paths.color);
  cas.set_frame_id(paths.stem);
  cas.set_stamp_ns(detail::StampFromStem(paths.stem));
  cas.color() = std::move(color);
  cas.depth() = std::move(depth);
  cas.intrinsics() = k;
  cas.cloud() = std::move(cloud);
  cas.camera_to_world() = poses_.Find(paths.stem, index);
  if (!cas.camera_to_world()) cas.camera_to_world() = FindViewpointFile(directory_, paths.stem);
  return cas;
}

}  // namespace percas
