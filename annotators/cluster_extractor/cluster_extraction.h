#pragma once

#include <Eigen/Core>
#include <vector>

#include "percas/cas/point_cloud.h"
#include "percas/cas/roi.h"

namespace percas::annotators {

struct ClusterOptions {
  float min_height = 0.012f;  // above the plane, metres: lower points are the plane itself
  float max_height = 0.6f;
  // Neighbouring points closer than tolerance · max(1, depth) are connected.
  float tolerance = 0.015f;
  int min_points = 100;
  int max_points = 500000;
};

// Object hypotheses on a supporting plane: the points between min_height and
// max_height above it whose projection falls inside its hull, split into
// connected components. Organized clouds connect 8-neighbour pixels; other
// clouds use PCL's Euclidean clustering. Largest first.
std::vector<std::vector<int>> ExtractClusters(const PointCloud& cloud, const Eigen::Vector4f& plane,
                                              const std::vector<Eigen::Vector3f>& hull,
                                              const ClusterOptions& options);

// Pixel bounding box of cloud indices in an organized cloud of this width.
Roi RoiOf(const std::vector<int>& indices, int width);

}  // namespace percas::annotators
