#pragma once

#include <string>
#include <vector>

#include "percas/cas/camera_intrinsics.h"
#include "percas/io/camera_poses.h"
#include "percas/io/frame_source.h"

namespace percas {

// A directory with rgb/ and depth/ images (PNG; depth 16-bit, units given
// by camera.yaml's depth_scale, millimetres by default) paired by file stem,
// and camera.yaml with width, height, fx, fy, cx, cy[, depth_scale]. Each
// frame gets colour, depth, intrinsics and the organized cloud back-projected
// from depth. An optional poses.txt gives camera poses.
class RgbdSource final : public FrameSource {
 public:
  explicit RgbdSource(const std::string& directory);
  std::size_t size() const override { return frames_.size(); }
  std::string source_of(std::size_t index) const override { return frames_.at(index).color; }
  Cas Read(std::size_t index) const override;

  const CameraIntrinsics& intrinsics() const noexcept { return intrinsics_; }

 private:
  struct FramePaths {
    std::string stem;
    std::string color;
    std::string depth;
  };
  std::string directory_;
  std::vector<FramePaths> frames_;
  CameraIntrinsics intrinsics_;
  CameraPoses poses_;
};

// Reads camera.yaml; throws IoError naming the file and the key at fault.
CameraIntrinsics ReadCameraYaml(const std::string& path);

}  // namespace percas
