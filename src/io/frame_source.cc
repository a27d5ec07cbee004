#include "percas/io/frame_source.h"

#include "percas/error.h"
#include "percas/io/pcd_source.h"
#include "percas/io/rgbd_source.h"

namespace percas {

std::unique_ptr<FrameSource> OpenFrameSource(const SourceConfig& config,
                                             const std::vector<std::string>& inputs) {
  std::vector<std::string> paths = inputs;
  if (paths.empty() && !config.path.empty()) paths.push_back(config.path);
  if (paths.empty()) {
    throw IoError("no input: give --input or set source.path in the pipeline");
  }
  if (config.type == "pcd") return std::make_unique<PcdSource>(paths);
  if (config.type == "rgbd") {
    if (paths.size() != 1) throw IoError("an rgbd source reads exactly one directory");
    return std::make_unique<RgbdSource>(paths.front());
  }
  if (config.type == "memory") {
    throw IoError("a memory source is opened with OpenMemorySource (percas/memory/memory_source.h)");
  }
  throw IoError("unknown frame source type '" + config.type + "'");
}

}  // namespace percas
