#include "sensor_view.h"

#include <algorithm>
#include <cmath>

namespace percas::annotators {

SensorView::SensorView(const PointCloud& cloud) : cloud_(cloud) {
  std::vector<float> us, vs;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const auto& p = cloud.positions()[i];
    if (!PointCloud::IsValid(p) || p.z() <= 0.05f) continue;
    front_.push_back(static_cast<int>(i));
    us.push_back(p.x() / p.z());
    vs.push_back(p.y() / p.z());
  }
  if (front_.size() < 1000) return;
  // The extent without the outer 0.5 % on each side (strays would stretch it).
  auto range = [](std::vector<float> values) {
    const auto lo = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 200);
    const auto hi = values.end() - 1 - static_cast<std::ptrdiff_t>(values.size() / 200);
    std::nth_element(values.begin(), lo, values.end());
    const float low = *lo;
    std::nth_element(values.begin(), hi, values.end());
    return std::make_pair(low, *hi);
  };
  const auto [u0, u1] = range(us);
  const auto [v0, v1] = range(vs);
  const double area = std::max(1e-6, static_cast<double>(u1 - u0) * static_cast<double>(v1 - v0));
  // A tenth coarser than one point per pixel: a grid as fine as the
  // sensor's own, but not aligned with it, leaves lines of empty pixels
  // that cut surfaces apart in the image.
  const double f = 0.9 * std::sqrt(static_cast<double>(front_.size()) / area);
  const int w = std::clamp(static_cast<int>(std::ceil((u1 - u0) * f)) + 1, 2, 4096);
  const int h = std::clamp(static_cast<int>(std::ceil((v1 - v0) * f)) + 1, 2, 4096);
  pixel_of_.assign(cloud.size(), -1);
  nearest_.assign(static_cast<std::size_t>(w) * h, -1);
  for (std::size_t k = 0; k < front_.size(); ++k) {
    const int u = static_cast<int>((us[k] - u0) * f), v = static_cast<int>((vs[k] - v0) * f);
    if (u < 0 || v < 0 || u >= w || v >= h) continue;
    const int i = front_[k];
    const auto px = static_cast<std::size_t>(v) * w + u;
    pixel_of_[static_cast<std::size_t>(i)] = static_cast<int>(px);
    int& best = nearest_[px];
    if (best < 0 || cloud.positions()[static_cast<std::size_t>(i)].z() < cloud.positions()[static_cast<std::size_t>(best)].z()) {
      best = i;
    }
  }
  image_ = PointCloud(w, h);
  for (std::size_t px = 0; px < nearest_.size(); ++px) {
    if (nearest_[px] >= 0) image_.positions()[px] = cloud.positions()[static_cast<std::size_t>(nearest_[px])];
  }
  if (cloud.has_normals()) {
    image_.EnableNormals();
    for (std::size_t px = 0; px < nearest_.size(); ++px) {
      if (nearest_[px] >= 0) image_.normals()[px] = cloud.normals()[static_cast<std::size_t>(nearest_[px])];
    }
  }
}

std::vector<int> SensorView::PixelsOf(const std::vector<int>& points) const {
  std::vector<int> pixels;
  if (empty()) return pixels;
  for (int i : points) {
    const int px = pixel_of_[static_cast<std::size_t>(i)];
    if (px >= 0 && nearest_[static_cast<std::size_t>(px)] == i) pixels.push_back(px);
  }
  return pixels;
}

std::vector<std::vector<int>> SensorView::PixelsOf(const std::vector<std::vector<int>>& clusters) const {
  std::vector<std::vector<int>> pixels;
  pixels.reserve(clusters.size());
  for (const auto& c : clusters) pixels.push_back(PixelsOf(c));
  return pixels;
}

std::vector<int> SensorView::PointsOf(const std::vector<int>& pixels, const std::vector<char>& excluded,
                                      float tolerance) const {
  std::vector<int> points;
  if (empty() || pixels.empty()) return points;
  std::vector<char> wanted(nearest_.size(), 0);
  for (int px : pixels) wanted[static_cast<std::size_t>(px)] = 1;
  for (int i : front_) {
    const int px = pixel_of_[static_cast<std::size_t>(i)];
    if (px < 0 || !wanted[static_cast<std::size_t>(px)] || excluded[static_cast<std::size_t>(i)]) continue;
    const auto& p = cloud_.positions()[static_cast<std::size_t>(i)];
    const auto& q = cloud_.positions()[static_cast<std::size_t>(nearest_[static_cast<std::size_t>(px)])];
    if ((p - q).norm() > tolerance * std::max(1.f, q.z())) continue;
    points.push_back(i);
  }
  return points;
}

}  // namespace percas::annotators
