#pragma once

#include <string>
#include <vector>

#include "percas/io/camera_poses.h"
#include "percas/io/frame_source.h"

namespace percas {

// PCD files, from a list of files and directories (each directory's *.pcd in
// natural order: frame2 before frame10). Each frame gets the cloud and, when
// the cloud is organized and coloured, the matching colour image. A
// poses.txt (or pose.txt) beside the files gives camera poses (see camera_poses.h).
class PcdSource final : public FrameSource {
 public:
  explicit PcdSource(const std::vector<std::string>& inputs);
  std::size_t size() const override { return files_.size(); }
  std::string source_of(std::size_t index) const override { return files_.at(index); }
  Cas Read(std::size_t index) const override;

 private:
  std::vector<std::string> files_;
  CameraPoses poses_;
};

}  // namespace percas
