#include "cluster_roi.h"

#include <algorithm>
#include <limits>

namespace percas::annotators {

Roi RoiOf(const std::vector<int>& indices, int width) {
  if (indices.empty() || width <= 0) return {};
  int min_u = width, min_v = std::numeric_limits<int>::max(), max_u = -1, max_v = -1;
  for (int i : indices) {
    const int u = i % width, v = i / width;
    min_u = std::min(min_u, u);
    max_u = std::max(max_u, u);
    min_v = std::min(min_v, v);
    max_v = std::max(max_v, v);
  }
  return Roi{min_u, min_v, max_u - min_u + 1, max_v - min_v + 1};
}

std::vector<char> MemberMask(std::size_t size, const std::vector<std::vector<int>>& clusters) {
  std::vector<char> mask(size, 0);
  for (const auto& c : clusters) {
    for (int i : c) mask[static_cast<std::size_t>(i)] = 1;
  }
  return mask;
}

}  // namespace percas::annotators
