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

}  // namespace percas::annotators
