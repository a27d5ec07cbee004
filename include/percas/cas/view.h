#pragma once

#include <optional>
#include <string_view>

#include "percas/types/enum_names.h"

namespace percas {

// The artifacts of a frame that a frame source provides and annotators read
// or write. Contracts name them so that a pipeline can be checked before the
// first frame: a step that reads `normals` needs an earlier step writing them.
enum class View {
  kColor,       // colour image (RGB8)
  kDepth,       // depth image (uint16, CameraIntrinsics::depth_scale)
  kCloud,       // point cloud positions (+ colours when the source has them)
  kNormals,     // per-point normals in the cloud
  kLabels,      // per-point labels in the cloud
  kIntrinsics,  // camera intrinsics
  kCameraPose,  // camera-to-world transform
  kHypotheses,  // object hypotheses
  // Per-point colour label: the cloud attribute "color_label" holds an index
  // into the frame's percas.ColorSegmentation labels, NaN where unlabelled.
  kColorLabels,
};
PERCAS_ENUM_NAMES(View, "color", "depth", "cloud", "normals", "labels", "intrinsics", "camera_pose",
                  "hypotheses", "color_labels")

// Name of the cloud attribute behind View::kColorLabels.
inline constexpr const char* kColorLabelAttribute = "color_label";

std::optional<View> ParseView(std::string_view name) noexcept;

}  // namespace percas
