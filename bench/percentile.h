#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

namespace percas::bench {

// The nearest-rank percentile (q in [0, 1]) of the values; 0 for none.
inline double Percentile(std::vector<double> values, double q) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  return values[static_cast<std::size_t>(q * static_cast<double>(values.size() - 1) + 0.5)];
}

}  // namespace percas::bench
