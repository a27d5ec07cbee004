#include "enclosed_floors.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>

#include "common/cluster_roi.h"
#include "common/organized_components.h"
#include "sensor_view.h"

namespace percas::annotators {
namespace {

// What borders one low component in the image.
struct Border {
  std::map<int, std::size_t> pixels;  // 8-neighbours outside it by owner (-1: the plane, other low surfaces)
  std::size_t valid = 0;
  // Per cluster, the neighbours that touch the floor in 3-D (not across a
  // depth step), and of those the ones facing up like it.
  std::map<int, std::size_t> touching, smooth;
};

Border BorderOf(const PointCloud& cloud, const std::vector<int>& component, int k,
                const std::vector<int>& component_of, const std::vector<int>& owner, const std::vector<char>& low,
                const Eigen::Vector3f& up, const EnclosedFloorOptions& o) {
  Border b;
  const int w = cloud.width(), h = cloud.height();
  const float smooth_dot = std::cos(o.concavity_tolerance_deg * std::numbers::pi_v<float> / 180.f);
  for (int i : component) {
    const int u = i % w, v = i / w;
    const Eigen::Vector3f& p = cloud.positions()[static_cast<std::size_t>(i)];
    const float reach = o.tolerance * std::max(1.f, p.z());
    for (int dv = -1; dv <= 1; ++dv) {
      for (int du = -1; du <= 1; ++du) {
        const int nu = u + du, nv = v + dv;
        if (nu < 0 || nv < 0 || nu >= w || nv >= h) continue;
        const auto j = static_cast<std::size_t>(nv) * w + nu;
        if (component_of[j] == k || !PointCloud::IsValid(cloud.positions()[j])) continue;
        // Above the band but in no cluster (specks of a container's floor
        // too small to be one): no evidence either way.
        if (owner[j] < 0 && !low[j]) continue;
        ++b.pixels[owner[j]];
        ++b.valid;
        if (owner[j] < 0 || (cloud.positions()[j] - p).norm() > reach) continue;
        ++b.touching[owner[j]];
        if (cloud.has_normals() && cloud.normals()[j].allFinite() &&
            std::abs(cloud.normals()[j].dot(up)) >= smooth_dot) {
          ++b.smooth[owner[j]];
        }
      }
    }
  }
  return b;
}

// The share of the component's points over the footprint (on the plane)
// of the clusters around it.
float ShareInside(const PointCloud& cloud, const PlaneFrame& frame, const std::vector<int>& component,
                  const std::vector<std::vector<int>>& clusters, const Border& border) {
  std::vector<Eigen::Vector2f> around;
  for (const auto& [cluster, n] : border.pixels) {
    if (cluster < 0) continue;
    for (int i : clusters[static_cast<std::size_t>(cluster)]) {
      const Eigen::Vector3f q = frame.ToPlane(cloud.positions()[static_cast<std::size_t>(i)]);
      around.emplace_back(q.x(), q.y());
    }
  }
  const std::vector<Eigen::Vector2f> footprint = ConvexHull2D(std::move(around));
  std::size_t inside = 0;
  for (int i : component) {
    const Eigen::Vector3f q = frame.ToPlane(cloud.positions()[static_cast<std::size_t>(i)]);
    inside += InsideConvexPolygon(footprint, Eigen::Vector2f(q.x(), q.y()));
  }
  return static_cast<float>(inside) / static_cast<float>(component.size());
}

// A floor found: its points, and the cluster it joins (-1: a part of its own).
struct Floor {
  std::vector<int> points;
  int joins = -1;
};

// On an organized cloud.
std::vector<Floor> FindFloors(const PointCloud& cloud, const PlaneFrame& frame,
                              const std::vector<std::vector<int>>& clusters, const EnclosedFloorOptions& o) {
  std::vector<Floor> floors;
  std::vector<int> owner(cloud.size(), -1);
  for (std::size_t c = 0; c < clusters.size(); ++c) {
    for (int i : clusters[c]) owner[static_cast<std::size_t>(i)] = static_cast<int>(c);
  }
  // A floor lies within its container's box in the image: candidates are
  // searched there only, and the pixels just outside tell whether a
  // candidate continues into the plane. (The whole plane would cost more
  // than the clusters themselves.)
  const int w = cloud.width(), h = cloud.height();
  constexpr int kRing = 2;
  std::vector<char> in_box(cloud.size(), 0);  // 1: in a cluster's box; 2: in the ring around one
  for (const auto& c : clusters) {
    const Roi box = RoiOf(c, w);
    if (box.empty()) continue;
    const int u0 = box.x, v0 = box.y, u1 = box.x + box.width - 1, v1 = box.y + box.height - 1;
    for (int v = std::max(0, v0 - kRing); v <= std::min(h - 1, v1 + kRing); ++v) {
      for (int u = std::max(0, u0 - kRing); u <= std::min(w - 1, u1 + kRing); ++u) {
        char& b = in_box[static_cast<std::size_t>(v) * w + u];
        if (u >= u0 && u <= u1 && v >= v0 && v <= v1) {
          b = 1;
        } else if (b == 0) {
          b = 2;
        }
      }
    }
  }
  // `low`: under the band and in no cluster, where known (boxes and rings);
  // the candidates are those inside a box.
  std::vector<char> low(cloud.size(), 0), candidate(cloud.size(), 0);
  std::vector<float> height(cloud.size(), 0.f);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const auto& p = cloud.positions()[i];
    if (!in_box[i] || owner[i] >= 0 || !PointCloud::IsValid(p)) continue;
    height[i] = frame.ToPlane(p).z();
    low[i] = std::abs(height[i]) < o.below;
    candidate[i] = low[i] && in_box[i] == 1;
  }
  auto components = OrganizedComponents(cloud, candidate, o.tolerance);
  std::vector<int> component_of(cloud.size(), -1);
  for (std::size_t k = 0; k < components.size(); ++k) {
    for (int i : components[k]) component_of[static_cast<std::size_t>(i)] = static_cast<int>(k);
  }
  for (std::size_t k = 0; k < components.size(); ++k) {
    auto& component = components[k];
    if (static_cast<int>(component.size()) < o.min_points) continue;
    const Border border = BorderOf(cloud, component, static_cast<int>(k), component_of, owner, low, frame.normal(), o);
    // Clusters all round (a container is often several parts by now: its
    // inner and outer walls meet at creases too).
    std::size_t by_clusters = 0;
    for (const auto& [cluster, n] : border.pixels) by_clusters += cluster >= 0 ? n : 0;
    if (border.valid == 0 || static_cast<float>(by_clusters) < o.min_enclosure * static_cast<float>(border.valid)) {
      continue;
    }
    // The plane seen between objects, or the whole plane ringed by objects
    // in the image, reaches beyond their footprint.
    if (ShareInside(cloud, frame, component, clusters, border) < 0.9f) continue;
    std::vector<float> heights;
    heights.reserve(component.size());
    std::size_t facing_up = 0, with_normal = 0;
    for (int i : component) {
      heights.push_back(height[static_cast<std::size_t>(i)]);
      if (cloud.has_normals() && cloud.normals()[static_cast<std::size_t>(i)].allFinite()) {
        ++with_normal;
        facing_up += std::abs(cloud.normals()[static_cast<std::size_t>(i)].dot(frame.normal())) > 0.85f;
      }
    }
    const auto middle = heights.begin() + static_cast<std::ptrdiff_t>(heights.size() / 2);
    std::nth_element(heights.begin(), middle, heights.end());
    if (*middle < o.min_rise || (with_normal > 0 && 2 * facing_up < with_normal)) continue;
    // The cluster it meets most in 3-D; smoothly (most of that junction
    // faces up like the floor): it is that cluster's.
    int joined = -1;
    std::size_t most = 0;
    for (const auto& [cluster, n] : border.touching) {
      if (n > most) {
        most = n;
        joined = cluster;
      }
    }
    const auto smooth = joined >= 0 && border.smooth.count(joined) ? border.smooth.at(joined) : 0;
    floors.push_back(Floor{std::move(component), joined >= 0 && 2 * smooth > most ? joined : -1});
  }
  return floors;
}

// An unorganized cloud: floors are found in its SensorView, and each floor
// pixel takes along the other points in it near its own.
std::vector<Floor> FindFloorsThroughAView(const PointCloud& cloud, const PlaneFrame& frame,
                                          const std::vector<std::vector<int>>& clusters,
                                          const EnclosedFloorOptions& o) {
  const SensorView view(cloud);
  if (view.empty()) return {};
  std::vector<Floor> floors = FindFloors(view.image(), frame, view.PixelsOf(clusters), o);
  const std::vector<char> clustered = MemberMask(cloud.size(), clusters);
  for (auto& floor : floors) floor.points = view.PointsOf(floor.points, clustered, o.tolerance);
  return floors;
}

}  // namespace

void AddEnclosedFloors(const PointCloud& cloud, const PlaneFrame& frame, std::vector<std::vector<int>>& clusters,
                       const EnclosedFloorOptions& o) {
  if (clusters.empty()) return;
  std::vector<Floor> floors =
      cloud.organized() ? FindFloors(cloud, frame, clusters, o) : FindFloorsThroughAView(cloud, frame, clusters, o);
  for (auto& floor : floors) {
    if (floor.joins >= 0) {
      auto& c = clusters[static_cast<std::size_t>(floor.joins)];
      c.insert(c.end(), floor.points.begin(), floor.points.end());
    }
  }
  for (auto& floor : floors) {
    if (floor.joins < 0 && !floor.points.empty()) clusters.push_back(std::move(floor.points));
  }
}

}  // namespace percas::annotators
