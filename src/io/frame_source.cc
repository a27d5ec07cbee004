#include "percas/io/frame_source.h"

#include <filesystem>

#include "percas/error.h"
#include "percas/io/pcd_source.h"
#include "percas/io/rgbd_source.h"

namespace percas {

namespace fs = std::filesystem;

bool LooksLikeRgbdDirectory(const std::string& path) {
  std::error_code ec;
  const fs::path dir(path);
  if (!fs::is_directory(dir, ec)) return false;
  if (fs::is_directory(dir / "depth", ec) &&
      (fs::is_directory(dir / "rgb", ec) || fs::is_directory(dir / "color", ec))) {
    return true;
  }
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (entry.path().filename().string().rfind("depth_", 0) == 0 && entry.path().extension() == ".png") return true;
  }
  return false;
}

SourceKind DetectSourceKind(const std::vector<std::string>& inputs) {
  return inputs.size() == 1 && LooksLikeRgbdDirectory(inputs.front()) ? SourceKind::kRgbd : SourceKind::kPcd;
}

std::unique_ptr<FrameSource> OpenFrameSource(const SourceConfig& config,
                                             const std::vector<std::string>& inputs) {
  std::vector<std::string> paths = inputs;
  if (paths.empty() && !config.path.empty()) paths.push_back(config.path);
  if (paths.empty()) {
    throw IoError("no input: give --input or set source.path in the pipeline");
  }
  const SourceKind type = config.type == SourceKind::kAuto ? DetectSourceKind(paths) : config.type;
  if (type == SourceKind::kPcd) return std::make_unique<PcdSource>(paths);
  if (type == SourceKind::kRgbd) {
    if (paths.size() != 1) throw IoError("an rgbd source reads exactly one directory");
    return std::make_unique<RgbdSource>(paths.front());
  }
  if (type == SourceKind::kMemory) {
    throw IoError("a memory source is opened with OpenMemorySource (percas/memory/memory_source.h)");
  }
  throw IoError("unknown frame source type");
}

}  // namespace percas
