#include "low_parts.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "common/cluster_roi.h"
#include "common/organized_components.h"
#include "sensor_view.h"

namespace percas::annotators {
namespace {

constexpr int kWindow = 2;  // the 5×5 average's half size, pixels
// The plane's level nearby: a low quantile of each cell of this grid. A
// cell beside an object holds few free points of the plane, and a low part
// (a handle) can be a third of them: the median would be the part's level.
constexpr int kCell = 64;
constexpr double kLevelQuantile = 0.3;

// Per pixel, the mean of the defined (non-NaN) values in its 5×5 window;
// NaN where the pixel itself is undefined.
std::vector<float> WindowMean(const std::vector<float>& values, int w, int h) {
  const auto n = values.size();
  std::vector<float> row_sum(n, 0.f), row_count(n, 0.f);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      float s = 0.f, c = 0.f;
      for (int du = -kWindow; du <= kWindow; ++du) {
        const int x = u + du;
        if (x < 0 || x >= w) continue;
        const float value = values[static_cast<std::size_t>(v) * w + x];
        if (std::isnan(value)) continue;
        s += value;
        c += 1.f;
      }
      row_sum[static_cast<std::size_t>(v) * w + u] = s;
      row_count[static_cast<std::size_t>(v) * w + u] = c;
    }
  }
  std::vector<float> mean(n, std::numeric_limits<float>::quiet_NaN());
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const auto i = static_cast<std::size_t>(v) * w + u;
      if (std::isnan(values[i])) continue;
      float s = 0.f, c = 0.f;
      for (int dv = -kWindow; dv <= kWindow; ++dv) {
        const int y = v + dv;
        if (y < 0 || y >= h) continue;
        s += row_sum[static_cast<std::size_t>(y) * w + u];
        c += row_count[static_cast<std::size_t>(y) * w + u];
      }
      mean[i] = s / c;
    }
  }
  return mean;
}

float Median(std::vector<float> values) {
  if (values.empty()) return 0.f;
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

float Quantile(std::vector<float>& values, double q) {
  const auto at = values.begin() + static_cast<std::ptrdiff_t>(q * static_cast<double>(values.size() - 1));
  std::nth_element(values.begin(), at, values.end());
  return *at;
}

std::vector<int> LowSurfacesInImage(const PointCloud& cloud, const PlaneFrame& frame,
                                    const std::vector<std::vector<int>>& clusters, const LowPartOptions& o) {
  if (clusters.empty()) return {};
  const int w = cloud.width(), h = cloud.height();
  const auto n = cloud.size();
  const std::vector<char> clustered = MemberMask(n, clusters);
  // Near a cluster in the image: its box grown by a quarter of its size (a
  // handle sticks out beyond its container's box). All work is done in the
  // region round those boxes.
  struct Box {
    int u0, v0, u1, v1;
  };
  std::vector<Box> boxes;
  Box region{w, h, -1, -1};
  for (const auto& c : clusters) {
    const Roi roi = RoiOf(c, w);
    if (roi.empty()) continue;
    const int margin = std::max(8, (std::max(roi.width, roi.height) - 1) / 4);
    const Box b{std::max(0, roi.x - margin), std::max(0, roi.y - margin),
                std::min(w - 1, roi.x + roi.width - 1 + margin), std::min(h - 1, roi.y + roi.height - 1 + margin)};
    boxes.push_back(b);
    region = {std::min(region.u0, b.u0), std::min(region.v0, b.v0), std::max(region.u1, b.u1),
              std::max(region.v1, b.v1)};
  }
  if (boxes.empty()) return {};
  const int rw = region.u1 - region.u0 + 1, rh = region.v1 - region.v0 + 1;
  const auto rn = static_cast<std::size_t>(rw) * rh;
  auto pixel = [&](std::size_t r) {  // region index -> cloud index
    return static_cast<std::size_t>(region.v0 + static_cast<int>(r) / rw) * w + region.u0 + static_cast<int>(r) % rw;
  };
  std::vector<char> near(rn, 0);
  for (const Box& b : boxes) {
    for (int v = b.v0; v <= b.v1; ++v) {
      const auto row = static_cast<std::ptrdiff_t>(v - region.v0) * rw;
      std::fill(near.begin() + row + (b.u0 - region.u0), near.begin() + row + (b.u1 - region.u0) + 1, 1);
    }
  }
  // Heights of the free points near the clusters and low enough to be the
  // plane or a low part (higher free points, such as specks the band left
  // out, would lift the average of the plane around them).
  std::vector<float> height(rn, std::numeric_limits<float>::quiet_NaN());
  for (std::size_t r = 0; r < rn; ++r) {
    const std::size_t i = pixel(r);
    const auto& p = cloud.positions()[i];
    if (!near[r] || clustered[i] || !PointCloud::IsValid(p)) continue;
    const float z = frame.ToPlane(p).z();
    if (z > -o.below && z < 2.f * o.below) height[r] = z;
  }
  // Real tables are not flat, nor is a sensor's depth (a Kinect's bends by
  // millimetres across the view): heights are taken over the plane's level
  // nearby, per cell of a coarse grid, interpolated.
  {
    const int cells_u = (rw + kCell - 1) / kCell, cells_v = (rh + kCell - 1) / kCell;
    std::vector<float> global;
    for (std::size_t r = 0; r < rn; r += 7) {
      if (!std::isnan(height[r])) global.push_back(height[r]);
    }
    if (global.size() < 50) return {};
    const float global_level = Median(std::move(global));
    std::vector<float> cell_level(static_cast<std::size_t>(cells_u) * cells_v, global_level);
    std::vector<float> values;
    for (int cv = 0; cv < cells_v; ++cv) {
      for (int cu = 0; cu < cells_u; ++cu) {
        values.clear();
        for (int v = cv * kCell; v < std::min(rh, (cv + 1) * kCell); ++v) {
          for (int u = cu * kCell; u < std::min(rw, (cu + 1) * kCell); ++u) {
            const float z = height[static_cast<std::size_t>(v) * rw + u];
            if (!std::isnan(z)) values.push_back(z);
          }
        }
        if (values.size() >= kCell * kCell / 8) {
          cell_level[static_cast<std::size_t>(cv) * cells_u + cu] = Quantile(values, kLevelQuantile);
        }
      }
    }
    for (int v = 0; v < rh; ++v) {
      const float y = std::clamp((static_cast<float>(v) + 0.5f) / kCell - 0.5f, 0.f, static_cast<float>(cells_v - 1));
      const int y0 = static_cast<int>(y), y1 = std::min(y0 + 1, cells_v - 1);
      const float fy = y - static_cast<float>(y0);
      for (int u = 0; u < rw; ++u) {
        float& z = height[static_cast<std::size_t>(v) * rw + u];
        if (std::isnan(z)) continue;
        const float x = std::clamp((static_cast<float>(u) + 0.5f) / kCell - 0.5f, 0.f, static_cast<float>(cells_u - 1));
        const int x0 = static_cast<int>(x), x1 = std::min(x0 + 1, cells_u - 1);
        const float fx = x - static_cast<float>(x0);
        auto at = [&](int cu, int cv) { return cell_level[static_cast<std::size_t>(cv) * cells_u + cu]; };
        z -= (1 - fy) * ((1 - fx) * at(x0, y0) + fx * at(x1, y0)) + fy * ((1 - fx) * at(x0, y1) + fx * at(x1, y1));
      }
    }
  }
  const std::vector<float> smooth = WindowMean(height, rw, rh);
  // The plane's spread after averaging, robustly (most free points near
  // the clusters are the plane), in units of depth²: a structured-light or
  // stereo sensor's depth noise grows with the square of the range, so one
  // figure per frame fits near and far objects alike.
  std::vector<float> sample;
  for (std::size_t r = 0; r < rn; r += 3) {
    const float z = cloud.positions()[pixel(r)].z();
    if (!std::isnan(smooth[r]) && z > 0.f) sample.push_back(smooth[r] / (z * z));
  }
  if (sample.size() < 100) return {};
  const float level = Median(sample);
  for (float& s : sample) s = std::abs(s - level);
  const float rise_per_z2 = level + 4.f * 1.4826f * Median(sample);
  const Eigen::Vector3f up = frame.normal();
  const float facing_dot = std::cos(o.max_tilt_deg * std::numbers::pi_v<float> / 180.f);
  // Per cloud pixel (the components are found on the cloud), and the
  // threshold and height of each candidate by its cloud index.
  std::vector<char> candidate(n, 0);
  std::vector<float> rise(rn, 0.f);
  for (std::size_t r = 0; r < rn; ++r) {
    if (std::isnan(smooth[r])) continue;
    const std::size_t i = pixel(r);
    const float z = cloud.positions()[i].z();
    rise[r] = std::max(o.min_rise, rise_per_z2 * z * z);
    // The raw height must rise too: beside a part, the plane's own points
    // average some of the part in. Facing up: the foot of every object's
    // wall is below the band too, and would join its neighbours' parts.
    candidate[i] = smooth[r] >= rise[r] && height[r] >= 0.5f * rise[r] &&
                   (!cloud.has_normals() || !cloud.normals()[i].allFinite() ||
                    std::abs(cloud.normals()[i].dot(up)) >= facing_dot);
  }
  auto region_index = [&](int i) {
    return static_cast<std::size_t>(i / w - region.v0) * rw + static_cast<std::size_t>(i % w - region.u0);
  };
  std::vector<int> low;
  for (auto& component : OrganizedComponents(cloud, candidate, o.tolerance)) {
    if (static_cast<int>(component.size()) < o.min_points) continue;
    // Compact, not a thin ring of blurred depth round an object's base: at
    // least half the points have all four neighbours in it.
    std::size_t interior = 0;
    std::vector<float> heights, rises;
    for (int i : component) {
      const int u = i % w, v = i / w;
      const auto index = static_cast<std::size_t>(i);
      interior += u > 0 && u + 1 < w && v > 0 && v + 1 < h && candidate[index - 1] && candidate[index + 1] &&
                  candidate[index - static_cast<std::size_t>(w)] && candidate[index + static_cast<std::size_t>(w)];
      heights.push_back(height[region_index(i)]);
      rises.push_back(rise[region_index(i)]);
    }
    if (2 * interior < component.size() || Median(heights) < Median(rises)) continue;
    low.insert(low.end(), component.begin(), component.end());
  }
  return low;
}

}  // namespace

std::vector<int> LowSurfaces(const PointCloud& cloud, const PlaneFrame& frame,
                             const std::vector<std::vector<int>>& clusters, const LowPartOptions& options) {
  if (cloud.organized()) return LowSurfacesInImage(cloud, frame, clusters, options);
  const SensorView view(cloud);
  if (view.empty()) return {};
  const auto pixels = LowSurfacesInImage(view.image(), frame, view.PixelsOf(clusters), options);
  return view.PointsOf(pixels, MemberMask(cloud.size(), clusters), options.tolerance);
}

}  // namespace percas::annotators
