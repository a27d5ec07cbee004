#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

namespace percas::cli {

// Nearest-rank percentile (q in [0, 1]) of an unsorted copy; 0 when empty.
inline double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
  return v[std::clamp<std::size_t>(rank, 1, v.size()) - 1];
}

}  // namespace percas::cli
