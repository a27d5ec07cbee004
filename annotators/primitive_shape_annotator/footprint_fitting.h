#pragma once

#include <Eigen/Core>
#include <vector>

#include "percas/cas/point_cloud.h"
#include "percas/typesystem/footprint.h"

namespace percas::annotators {

struct FootprintOptions {
  float flat_height = 0.015f;      // below this height above the plane: flat
  float side_normal_cos = 0.5f;    // side points: |normal · plane normal| below this
  float distance = 0.003f;         // RANSAC inlier distance in the plane, metres
  // Two lines can follow a short arc, so a circle that explains this share
  // of what the lines explain already makes the footprint round (measured on
  // generated scenes: cylinders ≥ 0.88, boxes ≤ 0.66).
  float round_ratio = 0.78f;
  int max_points = 600;            // side points sampled for the fits
  int iterations = 200;

  template <class V>
  void Serialize(V& v) {
    v.Param("flat_height", flat_height, "lower hypotheses are flat, metres")
        .Range(0.0, 0.2);
    v.Param("distance", distance, "RANSAC inlier distance, metres").Range(0.0005, 0.05);
    v.Param("round_ratio", round_ratio,
            "round when the circle explains this share of what two lines explain")
        .Range(0.0, 2.0);
    v.Param("max_points", max_points, "side points sampled per hypothesis")
        .Range(20, 100000);
  }
};

struct FootprintFit {
  FootprintShape shape = FootprintShape::kBox;
  float circle_ratio = 0;
  float line_ratio = 0;
  float radius = 0;
  Eigen::Vector2f center = Eigen::Vector2f::Zero();  // circle centre in PlaneFrame (u, v)
  float height = 0;
};

// PSORR's footprint test: the hypothesis' side surface (points whose normal
// lies nearly in the plane) projected on the support plane is fitted with a
// circle and with two lines (PCL RANSAC). Round when the circle explains at
// least round_ratio of what the lines explain; flat under flat_height
// whatever the fit.
FootprintFit FitFootprint(const PointCloud& cloud, const std::vector<int>& indices,
                          const Eigen::Vector4f& plane, const FootprintOptions& options);

}  // namespace percas::annotators
