#pragma once

#include <vector>

#include "percas/cas/point_cloud.h"
#include "percas/typesystem/global_descriptor.h"

namespace percas::annotators {

struct GlobalDescriptorOptions {
  GlobalDescriptorMethod method = GlobalDescriptorMethod::kVfh;
  int max_points = 1500;  // evenly subsampled above this: VFH and ESF are shape statistics

  template <class V>
  void Serialize(V& v) {
    v.Param("method", method, "which descriptor");
    v.Param("max_points", max_points,
            "hypotheses with more points are evenly subsampled to this many").Range(10, 1000000);
  }
};

// The descriptor of the cloud's points at `indices` (VFH uses the cloud's
// normals; points or normals that are not finite are skipped), normalised to
// sum 1. Empty when fewer than 10 usable points remain.
std::vector<float> ComputeGlobalDescriptor(const PointCloud& cloud, const std::vector<int>& indices,
                                           const GlobalDescriptorOptions& options);

// Number of bins of a method's histogram: VFH 308, ESF 640.
int DescriptorBins(GlobalDescriptorMethod method) noexcept;

// Chi-squared distance between two normalised histograms, in [0, 1]: 0 for
// equal shapes (how recognition and identity compare descriptors).
float HistogramDistance(const std::vector<float>& a, const std::vector<float>& b);

}  // namespace percas::annotators
