#pragma once

#include <string>

#include "percas/cas/point_cloud.h"

namespace percas::annotators {

struct NormalEstimationOptions {
  // Organized clouds (integral images): relative depth change that breaks
  // smoothing (0.02 = 2 % of depth), and the smoothing window in pixels.
  float max_depth_change_factor = 0.02f;
  float smoothing_size = 10.f;
  // Unorganized clouds: neighbours per point (k-NN).
  int k_neighbours = 20;
};

// Fills cloud.normals() (unit, towards the sensor at the origin; NaN where
// none can be estimated); unorganized clouds also get the "curvature"
// attribute (surface variation of the neighbourhood).
void EstimateNormals(PointCloud& cloud, const NormalEstimationOptions& options);

}  // namespace percas::annotators
