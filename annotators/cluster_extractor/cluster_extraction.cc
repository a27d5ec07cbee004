#include "cluster_extraction.h"

#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>

#include <algorithm>
#include <limits>
#include <numeric>

#include "pcl_bridge.h"
#include "plane_geometry.h"

namespace percas::annotators {
namespace {

class UnionFind {
 public:
  explicit UnionFind(std::size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), 0); }
  std::size_t Find(std::size_t x) {
    while (parent_[x] != x) x = parent_[x] = parent_[parent_[x]];
    return x;
  }
  void Unite(std::size_t a, std::size_t b) {
    a = Find(a);
    b = Find(b);
    if (a != b) parent_[std::max(a, b)] = std::min(a, b);
  }

 private:
  std::vector<std::size_t> parent_;
};

std::vector<char> HeightBandMask(const PointCloud& cloud, const PlaneFrame& frame, const ClusterOptions& o) {
  std::vector<char> mask(cloud.size(), 0);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const auto& p = cloud.positions()[i];
    if (!PointCloud::IsValid(p)) continue;
    const float h = frame.ToPlane(p).z();
    mask[i] = h >= o.min_height && h <= o.max_height;
  }
  return mask;
}

float DistanceOutside(const std::vector<Eigen::Vector2f>& polygon, const Eigen::Vector2f& p) {
  if (InsideConvexPolygon(polygon, p)) return 0.f;
  float best = std::numeric_limits<float>::max();
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    const Eigen::Vector2f a = polygon[i], b = polygon[(i + 1) % polygon.size()];
    const Eigen::Vector2f ab = b - a;
    const float t = std::clamp((p - a).dot(ab) / std::max(ab.squaredNorm(), 1e-12f), 0.f, 1.f);
    best = std::min(best, (a + t * ab - p).norm());
  }
  return best;
}

bool StandsOnPlane(const PointCloud& cloud, const std::vector<int>& cluster, const PlaneFrame& frame,
                   const std::vector<Eigen::Vector2f>& footprint, const ClusterOptions& o) {
  std::size_t inside = 0;
  float lowest = std::numeric_limits<float>::max();
  Eigen::Vector2f centroid = Eigen::Vector2f::Zero();
  for (int i : cluster) {
    const Eigen::Vector3f q = frame.ToPlane(cloud.positions()[static_cast<std::size_t>(i)]);
    inside += InsideConvexPolygon(footprint, Eigen::Vector2f(q.x(), q.y()));
    lowest = std::min(lowest, q.z());
    centroid += Eigen::Vector2f(q.x(), q.y());
  }
  if (2 * inside >= cluster.size()) return true;
  centroid /= static_cast<float>(cluster.size());
  return lowest <= o.base_height && DistanceOutside(footprint, centroid) <= o.hull_margin;
}

std::vector<std::vector<int>> OrganizedComponents(const PointCloud& cloud, const std::vector<char>& mask,
                                                  const ClusterOptions& o) {
  const int w = cloud.width(), h = cloud.height();
  const auto& pts = cloud.positions();
  UnionFind sets(cloud.size());
  auto close = [&](std::size_t a, std::size_t b) {
    const float limit = o.tolerance * std::max(1.f, pts[a].z());
    return (pts[a] - pts[b]).squaredNorm() < limit * limit;
  };
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * w + u;
      if (!mask[i]) continue;
      // Right, down-left, down, down-right: each 8-neighbour pair once.
      const int du[] = {1, -1, 0, 1}, dv[] = {0, 1, 1, 1};
      for (int k = 0; k < 4; ++k) {
        const int nu = u + du[k], nv = v + dv[k];
        if (nu < 0 || nu >= w || nv >= h) continue;
        const std::size_t j = static_cast<std::size_t>(nv) * w + nu;
        if (mask[j] && close(i, j)) sets.Unite(i, j);
      }
    }
  }
  std::vector<std::vector<int>> clusters;
  std::vector<int> cluster_of(cloud.size(), -1);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (!mask[i]) continue;
    const std::size_t root = sets.Find(i);
    if (cluster_of[root] < 0) {
      cluster_of[root] = static_cast<int>(clusters.size());
      clusters.emplace_back();
    }
    clusters[static_cast<std::size_t>(cluster_of[root])].push_back(static_cast<int>(i));
  }
  return clusters;
}

std::vector<std::vector<int>> EuclideanComponents(const PointCloud& cloud, const std::vector<char>& mask,
                                                  const ClusterOptions& o) {
  const auto points = ToPclXyz(cloud);
  auto selected = std::make_shared<pcl::Indices>();
  for (std::size_t i = 0; i < mask.size(); ++i) {
    if (mask[i]) selected->push_back(static_cast<int>(i));
  }
  std::vector<std::vector<int>> clusters;
  if (selected->empty()) return clusters;
  auto tree = std::make_shared<pcl::search::KdTree<pcl::PointXYZ>>();
  tree->setInputCloud(points, selected);
  pcl::EuclideanClusterExtraction<pcl::PointXYZ> extraction;
  extraction.setClusterTolerance(o.tolerance);
  extraction.setMinClusterSize(1);
  extraction.setMaxClusterSize(static_cast<pcl::uindex_t>(cloud.size()));
  extraction.setSearchMethod(tree);
  extraction.setInputCloud(points);
  extraction.setIndices(selected);
  std::vector<pcl::PointIndices> found;
  extraction.extract(found);
  for (const auto& f : found) clusters.emplace_back(f.indices.begin(), f.indices.end());
  return clusters;
}

}  // namespace

std::vector<std::vector<int>> ExtractClusters(const PointCloud& cloud, const Eigen::Vector4f& plane,
                                              const std::vector<Eigen::Vector3f>& hull,
                                              const ClusterOptions& options) {
  const PlaneFrame frame(plane);
  std::vector<Eigen::Vector2f> footprint;
  for (const auto& h : hull) {
    const Eigen::Vector3f q = frame.ToPlane(h);
    footprint.emplace_back(q.x(), q.y());
  }
  footprint = ConvexHull2D(std::move(footprint));
  const auto mask = HeightBandMask(cloud, frame, options);
  auto clusters = cloud.organized() ? OrganizedComponents(cloud, mask, options)
                                    : EuclideanComponents(cloud, mask, options);
  clusters.erase(std::remove_if(clusters.begin(), clusters.end(),
                                [&](const std::vector<int>& c) {
                                  const auto n = static_cast<int>(c.size());
                                  return n < options.min_points || n > options.max_points ||
                                         !StandsOnPlane(cloud, c, frame, footprint, options);
                                }),
                 clusters.end());
  std::stable_sort(clusters.begin(), clusters.end(),
                   [](const auto& a, const auto& b) { return a.size() > b.size(); });
  return clusters;
}

Roi RoiOf(const std::vector<int>& indices, int width) {
  if (indices.empty() || width <= 0) return {};
  int min_u = width, min_v = std::numeric_limits<int>::max(), max_u = -1, max_v = -1;
  for (int i : indices) {
    const int u = i % width, v = i / width;
    min_u = std::min(min_u, u);
    max_u = std::max(max_u, u);
    min_v = std::min(min_v, v);
    max_v = std::max(max_v, v);
  }
  return Roi{min_u, min_v, max_u - min_u + 1, max_v - min_v + 1};
}

}  // namespace percas::annotators
