#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "cluster_extractor/cluster_extraction.h"
#include "percas/cas/point_cloud.h"

namespace percas::annotators::cluster_test {

// A real labelled frame segmented by ExtractClusters on its support plane:
// the per-point labels and the clusters.
struct Segmented {
  std::vector<std::uint32_t> truth;
  std::vector<std::vector<int>> clusters;
};

// An unorganized copy: the valid points only, in raster order.
PointCloud Unorganized(const PointCloud& cloud);

// Reads the PCD (an unorganized copy of it on request), estimates normals,
// detects planes and extracts the clusters on the support.
Segmented SegmentRealFrame(const std::string& path, const ClusterOptions& options, bool unorganized = false);

// The best IoU of a labelled part with any cluster.
double BestIou(const Segmented& s, std::uint32_t label);

}  // namespace percas::annotators::cluster_test
