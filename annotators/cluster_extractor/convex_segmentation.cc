#include "convex_segmentation.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <unordered_map>

#include "common/cluster_roi.h"
#include "common/union_find.h"
#include "sensor_view.h"

namespace percas::annotators {
namespace {

constexpr float kDegToRad = std::numbers::pi_v<float> / 180.f;

struct Patch {
  Eigen::Vector3d position_sum = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal_sum = Eigen::Vector3d::Zero();
  int points = 0;
  Eigen::Vector3f centroid() const { return (position_sum / points).cast<float>(); }
  Eigen::Vector3f normal() const { return normal_sum.normalized().cast<float>(); }
};

// The patch graph of one component: which patch every component point is
// in (-1: none, it joins a segment afterwards), the patches, and how many
// touching point pairs join each pair of patches.
struct PatchGraph {
  std::vector<int> patch_of;  // per component point
  std::vector<Patch> patches;
  std::unordered_map<std::uint64_t, int> contacts;  // key: low patch << 32 | high patch
  // Component-point neighbour pairs that touch, for attaching the points
  // without a patch.
  std::vector<std::pair<int, int>> touching;
};

std::uint64_t EdgeKey(int a, int b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(a) << 32) | static_cast<std::uint32_t>(b);
}

bool Touch(const Eigen::Vector3f& a, const Eigen::Vector3f& b, float tolerance) {
  const float limit = tolerance * std::max(1.f, a.z());
  return (a - b).squaredNorm() < limit * limit;
}

// Metres per pixel at one metre of depth, from horizontally adjacent valid
// points (the cloud carries no intrinsics; a median is robust to edges).
float PixelPitch(const PointCloud& cloud, const std::vector<int>& component) {
  const auto& pts = cloud.positions();
  std::vector<float> pitches;
  const std::size_t step = std::max<std::size_t>(1, component.size() / 2000);
  for (std::size_t k = 0; k < component.size(); k += step) {
    const int i = component[k];
    if ((i + 1) % cloud.width() == 0) continue;
    const auto& a = pts[static_cast<std::size_t>(i)];
    const auto& b = pts[static_cast<std::size_t>(i) + 1];
    if (!PointCloud::IsValid(a) || !PointCloud::IsValid(b) || a.z() <= 0.f) continue;
    pitches.push_back(std::abs(b.x() - a.x()) / a.z());
  }
  if (pitches.empty()) return 1.f / 525.f;  // a Kinect's VGA focal length
  std::nth_element(pitches.begin(), pitches.begin() + static_cast<long>(pitches.size() / 2), pitches.end());
  return std::max(pitches[pitches.size() / 2], 1e-5f);
}

float MedianDepth(const PointCloud& cloud, const std::vector<int>& component) {
  std::vector<float> z;
  const std::size_t step = std::max<std::size_t>(1, component.size() / 2000);
  for (std::size_t k = 0; k < component.size(); k += step) z.push_back(cloud.positions()[component[k]].z());
  std::nth_element(z.begin(), z.begin() + static_cast<long>(z.size() / 2), z.end());
  return std::max(z[z.size() / 2], 0.1f);
}

bool UsableNormal(const Eigen::Vector3f& n) { return n.allFinite() && n.squaredNorm() > 0.5f; }

// Organized clouds: patches are the smoothly connected pieces of the
// component inside each cell of a pixel grid whose cells span about
// patch_size at the component's depth.
PatchGraph OrganizedPatches(const PointCloud& cloud, const std::vector<int>& component,
                            const ConvexSegmentationOptions& o) {
  const int width = cloud.width();
  const auto& pts = cloud.positions();
  const auto& normals = cloud.normals();
  const Roi box = RoiOf(component, width);
  const int u0 = box.x, v0 = box.y, w = box.width, h = box.height;
  std::vector<int> local(static_cast<std::size_t>(w) * h, -1);  // ROI pixel -> component point
  for (std::size_t k = 0; k < component.size(); ++k) {
    const int i = component[k];
    local[static_cast<std::size_t>(i / width - v0) * w + (i % width - u0)] = static_cast<int>(k);
  }
  const float cell_f = o.patch_size / (MedianDepth(cloud, component) * PixelPitch(cloud, component));
  // At least 5 pixels: fewer points give too noisy a mean normal.
  const int cell = std::clamp(static_cast<int>(std::lround(cell_f)), 5, 64);
  const float smooth_cos = std::cos(30.f * kDegToRad);

  PatchGraph graph;
  UnionFind sets(component.size());
  auto point = [&](int k) -> const Eigen::Vector3f& { return pts[static_cast<std::size_t>(component[k])]; };
  auto normal = [&](int k) -> const Eigen::Vector3f& { return normals[static_cast<std::size_t>(component[k])]; };
  // Touching 4-neighbour pairs measure how long a boundary two patches share;
  // diagonal pairs would make patches that only meet at a corner adjacent.
  std::vector<std::pair<int, int>> four_neighbours;
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const int a = local[static_cast<std::size_t>(v) * w + u];
      if (a < 0) continue;
      const int du[] = {1, -1, 0, 1}, dv[] = {0, 1, 1, 1};
      for (int n = 0; n < 4; ++n) {
        const int nu = u + du[n], nv = v + dv[n];
        if (nu < 0 || nu >= w || nv >= h) continue;
        const int b = local[static_cast<std::size_t>(nv) * w + nu];
        if (b < 0 || !Touch(point(a), point(b), o.tolerance)) continue;
        graph.touching.emplace_back(a, b);
        if (n == 0 || n == 2) four_neighbours.emplace_back(a, b);
        const bool same_cell = u / cell == nu / cell && v / cell == nv / cell;
        if (same_cell && UsableNormal(normal(a)) && UsableNormal(normal(b)) && normal(a).dot(normal(b)) >= smooth_cos) {
          sets.Unite(static_cast<std::size_t>(a), static_cast<std::size_t>(b));
        }
      }
    }
  }
  // Tiny pieces (noise, NaN normals) carry no reliable normal.
  const int min_patch_points = std::max(6, cell * cell / 6);
  std::vector<int> root_size(component.size(), 0);
  for (std::size_t k = 0; k < component.size(); ++k) ++root_size[sets.Find(k)];
  graph.patch_of.assign(component.size(), -1);
  std::vector<int> patch_of_root(component.size(), -1);
  for (std::size_t k = 0; k < component.size(); ++k) {
    const std::size_t r = sets.Find(k);
    if (root_size[r] < min_patch_points || !UsableNormal(normal(static_cast<int>(k)))) continue;
    if (patch_of_root[r] < 0) {
      patch_of_root[r] = static_cast<int>(graph.patches.size());
      graph.patches.emplace_back();
    }
    const int p = patch_of_root[r];
    graph.patch_of[k] = p;
    Patch& patch = graph.patches[static_cast<std::size_t>(p)];
    patch.position_sum += point(static_cast<int>(k)).cast<double>();
    patch.normal_sum += normal(static_cast<int>(k)).cast<double>();
    ++patch.points;
  }
  for (const auto& [a, b] : four_neighbours) {
    const int pa = graph.patch_of[static_cast<std::size_t>(a)], pb = graph.patch_of[static_cast<std::size_t>(b)];
    if (pa >= 0 && pb >= 0 && pa != pb) ++graph.contacts[EdgeKey(pa, pb)];
  }
  return graph;
}

// Unorganized clouds: patches are the cells of a voxel grid of patch_size;
// cells that share a face, edge or corner and hold touching points
// (centroids within two cells) are adjacent.
PatchGraph VoxelPatches(const PointCloud& cloud, const std::vector<int>& component,
                        const ConvexSegmentationOptions& o) {
  PatchGraph graph;
  graph.patch_of.assign(component.size(), -1);
  const auto& pts = cloud.positions();
  const auto& normals = cloud.normals();
  auto key_of = [&](const Eigen::Vector3i& c) {
    return (static_cast<std::uint64_t>(c.x() & 0x1fffff) << 42) | (static_cast<std::uint64_t>(c.y() & 0x1fffff) << 21) |
           static_cast<std::uint64_t>(c.z() & 0x1fffff);
  };
  std::unordered_map<std::uint64_t, int> patch_of_cell;
  std::vector<Eigen::Vector3i> cell_of_patch;
  for (std::size_t k = 0; k < component.size(); ++k) {
    const auto i = static_cast<std::size_t>(component[k]);
    if (!UsableNormal(normals[i])) continue;
    const Eigen::Vector3i c = (pts[i] / o.patch_size).array().floor().cast<int>();
    auto [it, added] = patch_of_cell.try_emplace(key_of(c), static_cast<int>(graph.patches.size()));
    if (added) {
      graph.patches.emplace_back();
      cell_of_patch.push_back(c);
    }
    Patch& patch = graph.patches[static_cast<std::size_t>(it->second)];
    patch.position_sum += pts[i].cast<double>();
    patch.normal_sum += normals[i].cast<double>();
    ++patch.points;
    graph.patch_of[k] = it->second;
  }
  const float reach = 2.f * o.patch_size;
  for (std::size_t p = 0; p < graph.patches.size(); ++p) {
    for (int dx = -1; dx <= 1; ++dx) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dz = -1; dz <= 1; ++dz) {
          const auto it = patch_of_cell.find(key_of(cell_of_patch[p] + Eigen::Vector3i(dx, dy, dz)));
          if (it == patch_of_cell.end() || it->second <= static_cast<int>(p)) continue;
          const auto q = static_cast<std::size_t>(it->second);
          if ((graph.patches[p].centroid() - graph.patches[q].centroid()).norm() > reach) continue;
          graph.contacts[EdgeKey(static_cast<int>(p), it->second)] =
              std::min(graph.patches[p].points, graph.patches[q].points);
        }
      }
    }
  }
  return graph;
}

}  // namespace

bool ConvexlyConnected(const Eigen::Vector3f& x1, const Eigen::Vector3f& n1, const Eigen::Vector3f& x2,
                       const Eigen::Vector3f& n2, const ConvexSegmentationOptions& o) {
  const Eigen::Vector3f offset = x1 - x2;
  const float distance = offset.norm();
  if (distance < 1e-6f) return true;
  const Eigen::Vector3f d = offset / distance;
  const float alpha = std::acos(std::clamp(n1.dot(n2), -1.f, 1.f)) / kDegToRad;
  const bool convex = (n1 - n2).dot(d) > 0.f;
  if (!convex && alpha >= o.concavity_tolerance_deg) return false;
  if (!o.sanity_check) return true;
  // Singular configurations: patches on two parallel-ish surfaces offset
  // along the crease direction look convex without being joined by a
  // surface. LCCP cuts them when the offset is nearly along n1 × n2,
  // with a threshold that grows with the angle between the normals.
  const Eigen::Vector3f s = n1.cross(n2);
  if (s.norm() < 1e-3f) return true;
  const float along = std::abs(s.normalized().dot(d));
  const float theta = std::acos(std::clamp(along, 0.f, 1.f)) / kDegToRad;  // min angle of ±d to s
  const float theta_threshold = 60.f / (1.f + std::exp(-0.25f * (alpha - 25.f)));
  return theta >= theta_threshold;
}

std::vector<std::vector<int>> SplitAtConcaveBoundaries(const PointCloud& cloud, const std::vector<int>& component,
                                                       const ConvexSegmentationOptions& options) {
  if (component.empty()) return {};
  if (!cloud.has_normals()) return {component};
  PatchGraph graph =
      cloud.organized() ? OrganizedPatches(cloud, component, options) : VoxelPatches(cloud, component, options);
  const std::size_t n = graph.patches.size();
  if (n < 2) return {component};

  UnionFind segments(n);
  for (const auto& [key, count] : graph.contacts) {
    const auto a = static_cast<std::size_t>(key >> 32), b = static_cast<std::size_t>(key & 0xffffffffu);
    const Patch& pa = graph.patches[a];
    const Patch& pb = graph.patches[b];
    if (ConvexlyConnected(pa.centroid(), pa.normal(), pb.centroid(), pb.normal(), options)) segments.Unite(a, b);
  }
  // Every component point gets its patch's segment; points without a patch
  // take the segment of a touching point, spreading until all are reached.
  std::vector<int> segment_of(component.size(), -1);
  for (std::size_t k = 0; k < component.size(); ++k) {
    if (graph.patch_of[k] >= 0) segment_of[k] = static_cast<int>(graph.patch_of[k]);
  }
  for (bool changed = true; changed;) {
    changed = false;
    for (const auto& [a, b] : graph.touching) {
      int& sa = segment_of[static_cast<std::size_t>(a)];
      int& sb = segment_of[static_cast<std::size_t>(b)];
      if (sa < 0 && sb >= 0) {
        sa = sb;
        changed = true;
      } else if (sb < 0 && sa >= 0) {
        sb = sa;
        changed = true;
      }
    }
  }

  // Small segments join the neighbour they share most contacts with,
  // smallest first, so that slivers along a cut do not survive as objects.
  // Contacts are touching point pairs where the cloud has them (organized),
  // so that a segment ringed by points without a patch still finds its
  // neighbour; patch contacts otherwise.
  auto segment_contacts = [&] {
    std::unordered_map<std::uint64_t, int> between;
    auto add = [&](std::size_t a, std::size_t b, int count) {
      const auto ra = static_cast<int>(segments.Find(a)), rb = static_cast<int>(segments.Find(b));
      if (ra != rb) between[EdgeKey(ra, rb)] += count;
    };
    if (!graph.touching.empty()) {
      for (const auto& [a, b] : graph.touching) {
        const int sa = segment_of[static_cast<std::size_t>(a)], sb = segment_of[static_cast<std::size_t>(b)];
        if (sa >= 0 && sb >= 0) add(static_cast<std::size_t>(sa), static_cast<std::size_t>(sb), 1);
      }
    } else {
      for (const auto& [key, count] : graph.contacts) add(key >> 32, key & 0xffffffffu, count);
    }
    return between;
  };
  std::vector<int> points_of(n, 0);
  for (int s : segment_of) {
    if (s >= 0) ++points_of[segments.Find(static_cast<std::size_t>(s))];
  }
  for (int round = 0; round < 6; ++round) {
    std::vector<std::pair<int, int>> best(n, {-1, 0});  // small segment -> (neighbour, contacts)
    for (const auto& [key, count] : segment_contacts()) {
      const int a = static_cast<int>(key >> 32), b = static_cast<int>(key & 0xffffffffu);
      for (auto [small, other] : {std::pair{a, b}, std::pair{b, a}}) {
        if (points_of[static_cast<std::size_t>(small)] >= options.min_segment_points) continue;
        auto& slot = best[static_cast<std::size_t>(small)];
        if (count > slot.second || (count == slot.second && other < slot.first)) slot = {other, count};
      }
    }
    std::vector<int> order;
    for (std::size_t s = 0; s < n; ++s) {
      if (best[s].first >= 0) order.push_back(static_cast<int>(s));
    }
    if (order.empty()) break;
    std::sort(order.begin(), order.end(), [&](int a, int b) {
      return points_of[static_cast<std::size_t>(a)] < points_of[static_cast<std::size_t>(b)];
    });
    for (int s : order) {
      const auto root = segments.Find(static_cast<std::size_t>(s));
      if (static_cast<int>(root) != s || points_of[root] >= options.min_segment_points) continue;
      const auto target = segments.Find(static_cast<std::size_t>(best[static_cast<std::size_t>(s)].first));
      if (target == root) continue;
      const int total = points_of[root] + points_of[target];
      segments.Unite(root, target);
      points_of[segments.Find(root)] = total;
    }
  }
  for (int& s : segment_of) {
    if (s >= 0) s = static_cast<int>(segments.Find(static_cast<std::size_t>(s)));
  }
  std::unordered_map<int, std::size_t> index_of_segment;
  std::vector<std::vector<int>> result;
  std::vector<int> orphans;  // no patch and no touching path to one (isolated noise)
  for (std::size_t k = 0; k < component.size(); ++k) {
    if (segment_of[k] < 0) {
      orphans.push_back(component[k]);
      continue;
    }
    auto [it, added] = index_of_segment.try_emplace(segment_of[k], result.size());
    if (added) result.emplace_back();
    result[it->second].push_back(component[k]);
  }
  std::stable_sort(result.begin(), result.end(), [](const auto& a, const auto& b) { return a.size() > b.size(); });
  if (result.empty()) return {component};
  result.front().insert(result.front().end(), orphans.begin(), orphans.end());
  std::sort(result.front().begin(), result.front().end());
  return result;
}

std::vector<std::vector<int>> SplitAtConcaveBoundaries(const SensorView& view, const PointCloud& cloud,
                                                       const std::vector<int>& component,
                                                       const ConvexSegmentationOptions& options) {
  if (component.empty()) return {};
  if (view.empty() || !cloud.has_normals()) return SplitAtConcaveBoundaries(cloud, component, options);
  const PointCloud& image = view.image();
  const std::vector<int> pixels = view.PixelsOf(component);
  if (pixels.empty()) return {component};
  const auto parts = SplitAtConcaveBoundaries(image, pixels, options);
  std::unordered_map<int, int> part_of_pixel;
  part_of_pixel.reserve(pixels.size());
  for (std::size_t k = 0; k < parts.size(); ++k) {
    for (int px : parts[k]) part_of_pixel.emplace(px, static_cast<int>(k));
  }
  std::vector<std::vector<int>> result(parts.size());
  const int w = image.width(), h = image.height();
  for (int i : component) {
    const int px = view.PixelOf(i);
    int part = 0;  // the largest
    if (px >= 0) {
      const int u = px % w, v = px / w;
      int best = std::numeric_limits<int>::max();
      for (int dv = -2; dv <= 2; ++dv) {
        for (int du = -2; du <= 2; ++du) {
          const int nu = u + du, nv = v + dv, d = du * du + dv * dv;
          if (nu < 0 || nv < 0 || nu >= w || nv >= h || d >= best) continue;
          const auto it = part_of_pixel.find(nv * w + nu);
          if (it == part_of_pixel.end()) continue;
          best = d;
          part = it->second;
        }
      }
    }
    result[static_cast<std::size_t>(part)].push_back(i);
  }
  result.erase(std::remove_if(result.begin(), result.end(), [](const auto& r) { return r.empty(); }), result.end());
  std::stable_sort(result.begin(), result.end(), [](const auto& a, const auto& b) { return a.size() > b.size(); });
  return result;
}

}  // namespace percas::annotators
