#include "sensor_view.h"

#include <algorithm>
#include <cmath>

namespace percas::annotators::psorr {

template <class Points>
void SensorView::Build(const Points& points) {
  const auto usable = [](const auto& p) { return p.z() > 0 && p.allFinite(); };
  double lo_u = 1e9, hi_u = -1e9, lo_v = 1e9, hi_v = -1e9;
  for (const auto& p : points) {
    if (!usable(p)) continue;
    const double u = static_cast<double>(p.x()) / p.z(), v = static_cast<double>(p.y()) / p.z();
    lo_u = std::min(lo_u, u), hi_u = std::max(hi_u, u);
    lo_v = std::min(lo_v, v), hi_v = std::max(hi_v, v);
  }
  if (lo_u > hi_u) return;
  u0_ = lo_u, v0_ = lo_v;
  width_ = static_cast<int>((hi_u - lo_u) / step_) + 1;
  height_ = static_cast<int>((hi_v - lo_v) / step_) + 1;
  nearest_.assign(static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_), 0.0f);
  for (const auto& p : points) {
    if (!usable(p)) continue;
    float& d = nearest_[Index(p.template cast<double>())];
    if (d == 0 || p.z() < d) d = static_cast<float>(p.z());
  }
}

SensorView::SensorView(const std::vector<Eigen::Vector3d>& points, double step) : step_(step) { Build(points); }
SensorView::SensorView(const std::vector<Eigen::Vector3f>& points, double step) : step_(step) { Build(points); }

std::size_t SensorView::Index(const Eigen::Vector3d& p) const {
  const int u = static_cast<int>((p.x() / p.z() - u0_) / step_), v = static_cast<int>((p.y() / p.z() - v0_) / step_);
  return static_cast<std::size_t>(v) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(u);
}

double SensorView::Nearest(const Eigen::Vector3d& p) const {
  if (!(p.z() > 0) || nearest_.empty()) return 0;
  const int u = static_cast<int>(std::floor((p.x() / p.z() - u0_) / step_));
  const int v = static_cast<int>(std::floor((p.y() / p.z() - v0_) / step_));
  // The nearest of the 3 × 3 bins around: a pose a few millimetres off at
  // an object's outline does not see through it.
  float best = 0;
  for (int dv = -1; dv <= 1; ++dv) {
    for (int du = -1; du <= 1; ++du) {
      const int x = u + du, y = v + dv;
      if (x < 0 || y < 0 || x >= width_ || y >= height_) continue;
      const float d = nearest_[static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(x)];
      if (d > 0 && (best == 0 || d < best)) best = d;
    }
  }
  return best;
}

}  // namespace percas::annotators::psorr
