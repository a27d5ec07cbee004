#include "depth_statistics.h"

#include <algorithm>
#include <vector>

namespace depth_statistics {

std::optional<DepthSummary> Summarize(const percas::PointCloud& cloud) {
  std::vector<float> depths;
  depths.reserve(cloud.size());
  for (const auto& p : cloud.positions()) {
    if (percas::PointCloud::IsValid(p)) depths.push_back(p.z());
  }
  if (depths.empty()) return std::nullopt;
  const auto middle = depths.begin() + static_cast<std::ptrdiff_t>(depths.size() / 2);
  std::nth_element(depths.begin(), middle, depths.end());
  DepthSummary s;
  s.median = *middle;
  const auto [lo, hi] = std::minmax_element(depths.begin(), depths.end());
  s.min = *lo;
  s.max = *hi;
  s.valid = depths.size();
  return s;
}

}  // namespace depth_statistics
