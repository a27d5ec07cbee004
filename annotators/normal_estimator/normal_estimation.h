#pragma once

#include <string>

#include "percas/cas/point_cloud.h"

namespace percas::annotators {

enum class OrganizedNormalMethod {
  kBoxGradient,  // ours: box-filtered central differences, edge-aware, multi-threaded
  kPcl,          // PCL's IntegralImageNormalEstimation (AVERAGE_3D_GRADIENT)
};

struct NormalEstimationOptions {
  OrganizedNormalMethod organized_method = OrganizedNormalMethod::kBoxGradient;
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

// The kBoxGradient method on its own. Per pixel, the horizontal and vertical
// central differences of the points are summed over a square window of
// `smoothing_size` pixels, and the normal is their cross product. The
// window shrinks near depth discontinuities (a jump of more than
// max_depth_change_factor · depth), so that normals of an object's edge do
// not mix with the background. It is the same estimate as PCL's
// AVERAGE_3D_GRADIENT, computed with summed-area tables in about a fifth of
// the time.
void EstimateOrganizedNormals(PointCloud& cloud, float max_depth_change_factor, float smoothing_size);

}  // namespace percas::annotators
