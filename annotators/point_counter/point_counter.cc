#include "point_counter.h"

namespace percas::point_counter {

PointCountResult CountPoints(const PointCloud& cloud, double min_depth, double max_depth) {
  PointCountResult result;
  result.total = static_cast<std::int64_t>(cloud.size());
  for (const auto& p : cloud.positions()) {
    if (!PointCloud::IsValid(p)) continue;
    ++result.finite;
    if (p.z() >= min_depth && p.z() <= max_depth) ++result.in_range;
  }
  return result;
}

}  // namespace percas::point_counter
