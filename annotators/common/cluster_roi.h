#pragma once

#include <vector>

#include "percas/cas/roi.h"

namespace percas::annotators {

// Pixel bounding box of cloud indices in an organized cloud of this width.
Roi RoiOf(const std::vector<int>& indices, int width);

// Per point of a cloud of `size` points: 1 where some cluster holds it.
std::vector<char> MemberMask(std::size_t size, const std::vector<std::vector<int>>& clusters);

}  // namespace percas::annotators
