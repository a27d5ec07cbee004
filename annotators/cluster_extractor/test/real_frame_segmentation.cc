#include "real_frame_segmentation.h"

#include <algorithm>

#include "normal_estimator/normal_estimation.h"
#include "percas/io/pcd_io.h"
#include "plane_annotator/plane_detection.h"

namespace percas::annotators::cluster_test {

PointCloud Unorganized(const PointCloud& cloud) {
  std::vector<std::size_t> keep;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (PointCloud::IsValid(cloud.positions()[i])) keep.push_back(i);
  }
  PointCloud flat(static_cast<int>(keep.size()), 1);
  flat.EnableLabels();
  for (std::size_t k = 0; k < keep.size(); ++k) {
    flat.positions()[k] = cloud.positions()[keep[k]];
    flat.labels()[k] = cloud.labels()[keep[k]];
  }
  return flat;
}

Segmented SegmentRealFrame(const std::string& path, const ClusterOptions& options, bool unorganized) {
  Segmented s;
  PointCloud cloud = unorganized ? Unorganized(ReadPcd(path)) : ReadPcd(path);
  s.truth = cloud.labels();
  EstimateNormals(cloud, {});
  for (const auto& p : DetectPlanes(cloud, std::nullopt, {})) {
    if (p.role == PlaneRole::kSupport) s.clusters = ExtractClusters(cloud, p.coefficients, p.hull, options);
  }
  return s;
}

double BestIou(const Segmented& s, std::uint32_t label) {
  std::int64_t points = 0;
  for (std::uint32_t l : s.truth) points += l == label;
  double best = 0;
  for (const auto& c : s.clusters) {
    std::int64_t shared = 0;
    for (int i : c) shared += s.truth[static_cast<std::size_t>(i)] == label;
    best = std::max(best, static_cast<double>(shared) /
                              static_cast<double>(points + static_cast<std::int64_t>(c.size()) - shared));
  }
  return best;
}

}  // namespace percas::annotators::cluster_test
