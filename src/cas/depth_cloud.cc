#include "percas/cas/depth_cloud.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

#include "percas/error.h"

namespace percas {

static_assert(sizeof(Rgb) == 3, "colours are copied as packed RGB rows");

namespace {

void CheckDepth(const Image& depth, const CameraIntrinsics& k) {
  if (depth.format() != PixelFormat::kMono16) {
    throw Error("depth image is " + std::string(PixelFormatName(depth.format())) + ", expected mono16");
  }
  if (depth.width() != k.width || depth.height() != k.height) {
    throw Error("depth image is " + std::to_string(depth.width()) + "x" + std::to_string(depth.height()) +
                " but the intrinsics are " + std::to_string(k.width) + "x" + std::to_string(k.height));
  }
}

// Building and checking share the factors and the arithmetic, so they agree
// to the bit. Per-column and per-row factors: one multiplication a
// coordinate instead of a division.
struct Projection {
  std::vector<double> x_factor;  // (u - cx) / fx
  std::vector<double> y_factor;  // (v - cy) / fy
  double depth_scale;

  explicit Projection(const CameraIntrinsics& k) : depth_scale(k.depth_scale) {
    x_factor.resize(static_cast<std::size_t>(k.width));
    y_factor.resize(static_cast<std::size_t>(k.height));
    for (int u = 0; u < k.width; ++u) x_factor[static_cast<std::size_t>(u)] = (u - k.cx) / k.fx;
    for (int v = 0; v < k.height; ++v) y_factor[static_cast<std::size_t>(v)] = (v - k.cy) / k.fy;
  }
  Eigen::Vector3f operator()(std::size_t u, std::size_t v, std::uint16_t d) const {
    const double z = d * depth_scale;
    return Eigen::Vector3f(static_cast<float>(x_factor[u] * z), static_cast<float>(y_factor[v] * z),
                           static_cast<float>(z));
  }
};

}  // namespace

PointCloud CloudFromDepth(const Image& depth, const CameraIntrinsics& k) {
  CheckDepth(depth, k);
  const Projection project(k);
  PointCloud cloud(k.width, k.height);
  auto& positions = cloud.positions();
  for (int v = 0; v < k.height; ++v) {
    const auto* d = depth.row<std::uint16_t>(v);
    Eigen::Vector3f* out = positions.data() + static_cast<std::size_t>(v) * k.width;
    for (int u = 0; u < k.width; ++u) {
      if (d[u] != 0) out[u] = project(static_cast<std::size_t>(u), static_cast<std::size_t>(v), d[u]);  // else NaN
    }
  }
  return cloud;
}

bool PositionsMatchDepth(const std::vector<Eigen::Vector3f>& positions, const Image& depth,
                         const CameraIntrinsics& k) {
  if (depth.format() != PixelFormat::kMono16 || depth.width() != k.width || depth.height() != k.height ||
      positions.size() != static_cast<std::size_t>(k.width) * static_cast<std::size_t>(k.height)) {
    return false;
  }
  const Projection project(k);
  for (int v = 0; v < k.height; ++v) {
    const auto* d = depth.row<std::uint16_t>(v);
    const Eigen::Vector3f* p = positions.data() + static_cast<std::size_t>(v) * k.width;
    for (int u = 0; u < k.width; ++u) {
      if (d[u] == 0) {
        if (!(std::isnan(p[u].x()) && std::isnan(p[u].y()) && std::isnan(p[u].z()))) return false;
      } else if (std::memcmp(p[u].data(),
                             project(static_cast<std::size_t>(u), static_cast<std::size_t>(v), d[u]).data(),
                             sizeof(Eigen::Vector3f)) != 0) {
        return false;
      }
    }
  }
  return true;
}

void ColorsFromImage(const Image& color, std::vector<Rgb>& colors) {
  if (color.format() != PixelFormat::kRgb8) {
    throw Error("colour image is " + std::string(PixelFormatName(color.format())) + ", expected rgb8");
  }
  const std::size_t w = static_cast<std::size_t>(color.width());
  colors.resize(w * static_cast<std::size_t>(color.height()));
  for (int v = 0; v < color.height(); ++v) {
    std::memcpy(static_cast<void*>(colors.data() + v * w), color.row<std::uint8_t>(v), w * 3);
  }
}

bool ColorsMatchImage(const std::vector<Rgb>& colors, const Image& color) {
  const std::size_t w = static_cast<std::size_t>(color.width());
  if (color.format() != PixelFormat::kRgb8 || colors.size() != w * static_cast<std::size_t>(color.height())) {
    return false;
  }
  for (int v = 0; v < color.height(); ++v) {
    if (std::memcmp(colors.data() + v * w, color.row<std::uint8_t>(v), w * 3) != 0) return false;
  }
  return true;
}

std::optional<CameraIntrinsics> EstimateIntrinsics(const PointCloud& cloud) {
  if (!cloud.organized()) return std::nullopt;
  // u = fx·(x/z) + cx and v = fy·(y/z) + cy, fitted on a grid of points.
  double su = 0, sa = 0, saa = 0, sau = 0, sv = 0, sb = 0, sbb = 0, sbv = 0;
  int n = 0;
  const int step = std::max(1, std::min(cloud.width(), cloud.height()) / 40);
  for (int v = 0; v < cloud.height(); v += step) {
    for (int u = 0; u < cloud.width(); u += step) {
      const Eigen::Vector3f& p = cloud.positions()[static_cast<std::size_t>(v) * cloud.width() + u];
      if (!PointCloud::IsValid(p) || p.z() <= 0) continue;
      const double a = p.x() / p.z(), b = p.y() / p.z();
      su += u, sa += a, saa += a * a, sau += a * u;
      sv += v, sb += b, sbb += b * b, sbv += b * v;
      ++n;
    }
  }
  if (n < 20) return std::nullopt;
  const double da = n * saa - sa * sa, db = n * sbb - sb * sb;
  if (std::abs(da) < 1e-12 || std::abs(db) < 1e-12) return std::nullopt;
  CameraIntrinsics k;
  k.width = cloud.width();
  k.height = cloud.height();
  k.fx = (n * sau - sa * su) / da;
  k.cx = (su - k.fx * sa) / n;
  k.fy = (n * sbv - sb * sv) / db;
  k.cy = (sv - k.fy * sb) / n;
  if (k.fx <= 0 || k.fy <= 0) return std::nullopt;
  return k;
}


}  // namespace percas
