#pragma once

#include <optional>

#include <percas/cas/point_cloud.h>

namespace depth_statistics {

// The annotator's parameters, declared once (percas describe, pipelines
// and tests all read them from here).
struct DepthStatisticsOptions {
  bool drop_empty = true;

  template <class V>
  void Serialize(V& v) {
    v.Param("drop_empty", drop_empty, "drop frames without any measurement");
  }
};

struct DepthSummary {
  double min = 0, median = 0, max = 0;
  std::size_t valid = 0;
};

// Depth (z) statistics of the measured points; nullopt when there are none.
std::optional<DepthSummary> Summarize(const percas::PointCloud& cloud);

}  // namespace depth_statistics
