#pragma once

#include <string>
#include <vector>

#include "percas/cas/camera_intrinsics.h"
#include "percas/io/camera_poses.h"
#include "percas/io/frame_source.h"

namespace percas {

// A directory of registered colour and depth images paired by file stem:
// rgb/ (or color/) beside depth/, or rgb_<stem>.png beside depth_<stem>.png.
// Depth is 16-bit PNG or PGM in units of camera.yaml's depth_scale
// (millimetres by default); camera.yaml holds width, height, fx, fy, cx, cy
// and optionally depth_scale. Each frame gets colour, depth, intrinsics and
// the organized cloud back-projected from depth. An optional poses.txt (or
// pose.txt) gives camera poses (see camera_poses.h).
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
