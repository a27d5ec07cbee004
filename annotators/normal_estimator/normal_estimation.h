#pragma once

#include <string>

#include "percas/cas/point_cloud.h"
#include "percas/types/enum_names.h"

namespace percas::annotators {

enum class OrganizedNormalMethod {
  kBoxGradient,  // ours: box-filtered central differences, edge-aware, multi-threaded
  kPcl,          // PCL's IntegralImageNormalEstimation (AVERAGE_3D_GRADIENT)
};
PERCAS_ENUM_NAMES(OrganizedNormalMethod, "box_gradient", "pcl")

struct NormalEstimationOptions {
  OrganizedNormalMethod organized_method = OrganizedNormalMethod::kBoxGradient;
  // Organized clouds (integral images): relative depth change that breaks
  // smoothing (0.02 = 2 % of depth), and the smoothing window in pixels.
  float max_depth_change_factor = 0.02f;
  float smoothing_size = 10.f;
  // Unorganized clouds: neighbours per point (k-NN).
  int k_neighbours = 20;

  template <class V>
  void Serialize(V& v) {
    v.Param("max_depth_change_factor", max_depth_change_factor,
            "organized: relative depth jump that stops smoothing across an edge")
        .Range(0.001, 1.0);
    v.Param("smoothing_size", smoothing_size, "organized: smoothing window, pixels")
        .Range(1.0, 100.0);
    v.Param("organized_method", organized_method,
            "organized: box_gradient (ours, fast, multi-threaded) or pcl (PCL's integral images)");
    v.Param("k_neighbours", k_neighbours, "unorganized: neighbours per point").Range(3, 200);
  }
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
