#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "percas/cas/point_cloud.h"
#include "percas/typesystem/primitive_fit.h"

namespace percas::annotators {

struct PrimitiveFitOptions {
  float distance = 0.006f;   // RANSAC inlier distance, metres
  int max_points = 400;      // points sampled per hypothesis
  int iterations = 300;
  float min_radius = 0.01f;
  float max_radius = 0.3f;
  float axis_tolerance_deg = 15.f;  // cylinders stand upright on the plane

  template <class V>
  void Serialize(V& v) {
    v.Param("distance", distance, "RANSAC inlier distance, metres").Range(0.0005, 0.05);
    v.Param("max_points", max_points, "points sampled per hypothesis").Range(20, 100000);
    v.Param("iterations", iterations, "RANSAC iterations per model").Range(10, 100000);
  }
};

struct ModelFit {
  PrimitiveModel model = PrimitiveModel::kCylinder;
  float inlier_ratio = 0;
  float radius = 0;
  Eigen::Vector3f center = Eigen::Vector3f::Zero();
  Eigen::Vector3f axis = Eigen::Vector3f::Zero();
};

// Sphere fit (PCL RANSAC) on an even sample of the points; nullopt when no
// model within the radius limits exists.
std::optional<ModelFit> FitSphere(const PointCloud& cloud, const std::vector<int>& indices,
                                  const PrimitiveFitOptions& options);
// Upright cylinder fit using normals on the side surface (points whose normal
// is within 60° of horizontal): its axis within axis_tolerance_deg of `up`;
// the inlier ratio is over those side points.
std::optional<ModelFit> FitCylinder(const PointCloud& cloud, const std::vector<int>& indices,
                                    const Eigen::Vector3f& up, const PrimitiveFitOptions& options);

}  // namespace percas::annotators
