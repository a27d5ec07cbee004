#pragma once

#include <cstdint>

#include "percas/cas/point_cloud.h"

namespace percas::annotators {

struct PointCountResult {
  std::int64_t total = 0;     // points in the cloud, valid or not
  std::int64_t finite = 0;    // points with finite coordinates
  std::int64_t in_range = 0;  // finite points with min_depth <= z <= max_depth
};

// The counter's parameters; Serialize is their one declaration (the
// annotator's `percas describe` and a pipeline's values both come from it).
struct PointCounterOptions {
  double min_depth = 0.0;
  double max_depth = 10.0;
  double min_valid_fraction = 0.0;

  template <class V>
  void Serialize(V& v) {
    v.Param("min_depth", min_depth, "nearest counted depth (z), metres").Range(0.0, 100.0);
    v.Param("max_depth", max_depth, "farthest counted depth (z), metres").Range(0.0, 100.0);
    v.Param("min_valid_fraction", min_valid_fraction,
            "frames whose fraction of counted points is below this are dropped")
        .Range(0.0, 1.0);
  }
  // Each value is range-checked on its own; this checks them together and
  // throws std::invalid_argument.
  void Validate() const;
};

// Counts the measured points of a cloud; depth is the z coordinate.
PointCountResult CountPoints(const PointCloud& cloud, double min_depth, double max_depth);

}  // namespace percas::annotators
