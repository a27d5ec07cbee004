#include "cluster_extraction.h"

#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>

#include "common/organized_components.h"
#include "common/pcl_bridge.h"
#include "common/plane_geometry.h"
#include "enclosed_floors.h"
#include "low_parts.h"
#include "sensor_view.h"

namespace percas::annotators {
namespace {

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

bool IsBoundingWall(const PointCloud& cloud, const std::vector<int>& cluster, const Eigen::Vector4f& support) {
  if (cluster.size() < 50) return false;
  const auto& pts = cloud.positions();
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int i : cluster) mean += pts[static_cast<std::size_t>(i)].cast<double>();
  mean /= static_cast<double>(cluster.size());
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (int i : cluster) {
    const Eigen::Vector3d r = pts[static_cast<std::size_t>(i)].cast<double>() - mean;
    covariance += r * r.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(covariance / static_cast<double>(cluster.size()));
  Eigen::Vector3f n = solver.eigenvectors().col(0).cast<float>();
  const Eigen::Vector3f up = support.head<3>();
  if (std::abs(n.dot(up)) > 0.26f) return false;  // not within 15° of vertical
  // At least 30 cm across: the plane's larger spread (standard deviation of
  // a uniform 30 cm span is 8.7 cm).
  if (std::sqrt(solver.eigenvalues()[2]) < 0.087) return false;
  float d = -n.dot(mean.cast<float>());
  if (d < 0) {  // the sensor on the positive side
    n = -n;
    d = -d;
  }
  std::size_t on_plane = 0;
  for (int i : cluster) on_plane += std::abs(n.dot(pts[static_cast<std::size_t>(i)]) + d) < 0.02f;
  if (static_cast<double>(on_plane) < 0.85 * static_cast<double>(cluster.size())) return false;
  // The support's points (every 3rd) more than 3 cm beyond the plane, on
  // the side away from the sensor.
  std::size_t on_support = 0, beyond = 0;
  for (std::size_t i = 0; i < cloud.size(); i += 3) {
    const auto& p = pts[i];
    if (!PointCloud::IsValid(p) || std::abs(up.dot(p) + support[3]) > 0.01f * std::max(1.f, p.z())) continue;
    ++on_support;
    beyond += n.dot(p) + d < -0.03f;
  }
  return on_support > 100 && static_cast<double>(beyond) < 0.02 * static_cast<double>(on_support);
}

void ClusterOptions::Validate() const {
  if (min_height >= max_height) throw std::invalid_argument("min_height must be below max_height");
  if (min_points > max_points) throw std::invalid_argument("min_points is above max_points");
}

std::vector<std::vector<int>> ExtractClusters(const PointCloud& cloud, const Eigen::Vector4f& plane,
                                              const std::vector<Eigen::Vector3f>& hull,
                                              const ClusterOptions& options) {
  const PlaneFrame frame(plane);
  const std::vector<Eigen::Vector2f> footprint = HullInPlane(frame, hull);
  auto mask = HeightBandMask(cloud, frame, options);
  auto clusters = cloud.organized() ? OrganizedComponents(cloud, mask, options.tolerance)
                                    : EuclideanComponents(cloud, mask, options);
  if (options.low_parts) {
    LowPartOptions low;
    low.below = options.min_height;
    low.tolerance = options.tolerance;
    low.min_points = options.min_points;
    // Only objects anchor them: a speck of a flat object's top that reaches
    // the band must not turn the object into a low surface of its own.
    std::vector<std::vector<int>> anchors;
    for (const auto& c : clusters) {
      if (static_cast<int>(c.size()) >= options.min_points) anchors.push_back(c);
    }
    const auto low_surfaces = LowSurfaces(cloud, frame, anchors, low);
    if (!low_surfaces.empty()) {
      for (int i : low_surfaces) mask[static_cast<std::size_t>(i)] = 1;
      clusters = cloud.organized() ? OrganizedComponents(cloud, mask, options.tolerance)
                                   : EuclideanComponents(cloud, mask, options);
    }
  }
  if (options.split_concave && cloud.has_normals()) {
    ConvexSegmentationOptions convexity = options.convexity;
    convexity.tolerance = options.tolerance;  // patches touch as the cluster's points do
    std::optional<SensorView> view;
    if (!cloud.organized()) view.emplace(cloud);
    std::vector<std::vector<int>> parts;
    for (const auto& component : clusters) {
      if (static_cast<int>(component.size()) < options.min_points) continue;
      for (auto& part : view ? SplitAtConcaveBoundaries(*view, cloud, component, convexity)
                             : SplitAtConcaveBoundaries(cloud, component, convexity)) {
        parts.push_back(std::move(part));
      }
    }
    clusters = std::move(parts);
  }
  clusters.erase(std::remove_if(clusters.begin(), clusters.end(),
                                [&](const std::vector<int>& c) {
                                  const auto n = static_cast<int>(c.size());
                                  return n < options.min_points || n > options.max_points ||
                                         !StandsOnPlane(cloud, c, frame, footprint, options) ||
                                         (options.drop_walls && IsBoundingWall(cloud, c, plane));
                                }),
                 clusters.end());
  if (options.enclosed_floors) {
    EnclosedFloorOptions floor;
    floor.below = options.min_height;
    floor.tolerance = options.tolerance;
    floor.min_points = std::max(options.min_points, options.convexity.min_segment_points);
    floor.concavity_tolerance_deg = options.convexity.concavity_tolerance_deg;
    AddEnclosedFloors(cloud, frame, clusters, floor);
  }

  std::stable_sort(clusters.begin(), clusters.end(),
                   [](const auto& a, const auto& b) { return a.size() > b.size(); });
  return clusters;
}

}  // namespace percas::annotators
