#pragma once

#include <vector>

#include "percas/cas/roi.h"

namespace percas::annotators {

// Pixel bounding box of cloud indices in an organized cloud of this width.
Roi RoiOf(const std::vector<int>& indices, int width);

}  // namespace percas::annotators
