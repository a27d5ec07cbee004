#include "point_counter.h"

#include <stdexcept>
#include <string>

namespace percas::annotators {

void PointCounterOptions::Validate() const {
  if (min_depth > max_depth) {
    throw std::invalid_argument("min_depth (" + std::to_string(min_depth) + ") is above max_depth (" +
                                std::to_string(max_depth) + ")");
  }
}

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

}  // namespace percas::annotators
