#pragma once

#include <string>
#include <vector>

#include "percas/io/camera_poses.h"
#include "percas/io/frame_source.h"

namespace percas {

// PCD files, from a list of files and directories (each directory's *.pcd in
// natural order: frame2 before frame10). Each frame gets the cloud and, when
// the cloud is organized and coloured, the matching colour image. A
// poses.txt (or pose.txt) in a file's directory gives camera poses (see
// camera_poses.h); ordered poses count frames within that directory.
class PcdSource final : public FrameSource {
 public:
  explicit PcdSource(const std::vector<std::string>& inputs);
  std::size_t size() const override { return frames_.size(); }
  std::string source_of(std::size_t index) const override { return frames_.at(index).path; }
  Cas Read(std::size_t index) const override;

 private:
  struct Frame {
    std::string path;
    std::size_t poses;         // index into pose_sets_: its directory's poses
    std::size_t index_in_dir;  // position in its directory, for ordered pose files
  };
  std::size_t PosesOf(const std::string& directory);

  std::vector<Frame> frames_;
  std::vector<std::string> pose_dirs_;
  std::vector<CameraPoses> pose_sets_;
};

}  // namespace percas
