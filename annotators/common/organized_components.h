#pragma once

#include <vector>

#include "percas/cas/point_cloud.h"

namespace percas::annotators {

// Connected components of the masked pixels of an organized cloud:
// 8-neighbours join when their points are closer than tolerance ·
// max(1, depth). In raster order of their first pixel.
std::vector<std::vector<int>> OrganizedComponents(const PointCloud& cloud, const std::vector<char>& mask,
                                                  float tolerance);

}  // namespace percas::annotators
