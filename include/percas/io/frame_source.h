#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "percas/cas/cas.h"
#include "percas/pipeline/pipeline_config.h"

namespace percas {

// An indexed sequence of frames. Read() is const and safe to call from
// another thread than the one processing, which lets the engine decode the
// next frame while the current one is analysed.
class FrameSource {
 public:
  virtual ~FrameSource() = default;
  virtual std::size_t size() const = 0;
  // The file or URI frame `index` comes from, for messages and output.
  virtual std::string source_of(std::size_t index) const = 0;
  // Throws IoError naming the file and the reason.
  virtual Cas Read(std::size_t index) const = 0;
};

// The source type an input implies when a descriptor does not pin one:
// "rgbd" for one directory with depth/ (beside rgb/ or color/) or
// depth_<stem> files, else "pcd".
SourceKind DetectSourceKind(const std::vector<std::string>& inputs);
// True for a directory laid out as an rgbd source reads it.
bool LooksLikeRgbdDirectory(const std::string& path);

// Opens the source a pipeline describes over `inputs` (files or
// directories; the descriptor's path when empty); a source without a type
// follows the input (DetectSourceKind). Throws IoError when an input does
// not exist or holds no frames.
std::unique_ptr<FrameSource> OpenFrameSource(const SourceConfig& config,
                                             const std::vector<std::string>& inputs);

}  // namespace percas
