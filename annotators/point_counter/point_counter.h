#pragma once

#include <cstdint>

#include "percas/cas/point_cloud.h"

namespace percas::point_counter {

struct PointCountResult {
  std::int64_t total = 0;     // points in the cloud, valid or not
  std::int64_t finite = 0;    // points with finite coordinates
  std::int64_t in_range = 0;  // finite points with min_depth <= z <= max_depth
};

// Counts the measured points of a cloud; depth is the z coordinate.
PointCountResult CountPoints(const PointCloud& cloud, double min_depth, double max_depth);

}  // namespace percas::point_counter
