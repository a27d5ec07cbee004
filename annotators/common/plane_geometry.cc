#include "plane_geometry.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace percas::annotators {
namespace {

float Cross(const Eigen::Vector2f& o, const Eigen::Vector2f& a, const Eigen::Vector2f& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

}  // namespace

PlaneFrame::PlaneFrame(const Eigen::Vector4f& coefficients) {
  const Eigen::Vector3f normal = coefficients.head<3>();
  const float norm = normal.norm();
  n_ = normal / norm;
  const float d = coefficients[3] / norm;
  origin_ = -d * n_;
  // Any vector not parallel to n seeds the in-plane basis.
  const Eigen::Vector3f seed = std::abs(n_.x()) < 0.9f ? Eigen::Vector3f::UnitX() : Eigen::Vector3f::UnitY();
  u_ = n_.cross(seed).normalized();
  v_ = n_.cross(u_);
}

Eigen::Vector3f PlaneFrame::ToPlane(const Eigen::Vector3f& p) const {
  const Eigen::Vector3f r = p - origin_;
  return Eigen::Vector3f(r.dot(u_), r.dot(v_), r.dot(n_));
}

Eigen::Vector3f PlaneFrame::FromPlane(const Eigen::Vector3f& q) const {
  return origin_ + q.x() * u_ + q.y() * v_ + q.z() * n_;
}

std::vector<Eigen::Vector2f> ConvexHull2D(std::vector<Eigen::Vector2f> points) {
  std::sort(points.begin(), points.end(), [](const Eigen::Vector2f& a, const Eigen::Vector2f& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  points.erase(std::unique(points.begin(), points.end()), points.end());
  if (points.size() < 3) return points;
  std::vector<Eigen::Vector2f> hull(2 * points.size());
  std::size_t k = 0;
  for (const auto& p : points) {
    while (k >= 2 && Cross(hull[k - 2], hull[k - 1], p) <= 0) --k;
    hull[k++] = p;
  }
  for (std::size_t i = points.size() - 1, lower = k + 1; i-- > 0;) {
    while (k >= lower && Cross(hull[k - 2], hull[k - 1], points[i]) <= 0) --k;
    hull[k++] = points[i];
  }
  hull.resize(k - 1);
  return hull;
}

float TopHeight(std::vector<float>& heights) {
  if (heights.empty()) return 0.f;
  const auto top = heights.begin() + static_cast<std::ptrdiff_t>((heights.size() - 1) * 99 / 100);
  std::nth_element(heights.begin(), top, heights.end());
  return *top;
}

std::vector<Eigen::Vector2f> HullInPlane(const PlaneFrame& frame, const std::vector<Eigen::Vector3f>& hull) {
  std::vector<Eigen::Vector2f> points;
  points.reserve(hull.size());
  for (const auto& h : hull) {
    const Eigen::Vector3f q = frame.ToPlane(h);
    points.emplace_back(q.x(), q.y());
  }
  return ConvexHull2D(std::move(points));
}

bool InsideConvexPolygon(const std::vector<Eigen::Vector2f>& polygon, const Eigen::Vector2f& p) {
  const std::size_t n = polygon.size();
  if (n < 3) return false;
  if (n < 8) {
    for (std::size_t i = 0; i < n; ++i) {
      if (Cross(polygon[i], polygon[(i + 1) % n], p) < 0) return false;
    }
    return true;
  }
  // Called for every pixel of a table: find the wedge around polygon[0]
  // holding p by bisection, O(log n), then test that wedge's edge.
  const Eigen::Vector2f& o = polygon[0];
  if (Cross(o, polygon[1], p) < 0 || Cross(o, polygon[n - 1], p) > 0) return false;
  std::size_t lo = 1, hi = n - 1;  // cross(o, polygon[lo], p) >= 0 > cross(o, polygon[hi], p), or on the last ray
  while (hi - lo > 1) {
    const std::size_t mid = (lo + hi) / 2;
    if (Cross(o, polygon[mid], p) >= 0) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return Cross(polygon[lo], polygon[hi], p) >= 0;
}

Rectangle2D MinAreaRectangle(const std::vector<Eigen::Vector2f>& hull) {
  Rectangle2D best;
  if (hull.empty()) return best;
  if (hull.size() == 1) {
    best.center = hull[0];
    return best;
  }
  float best_area = std::numeric_limits<float>::max();
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const Eigen::Vector2f edge = hull[(i + 1) % hull.size()] - hull[i];
    if (edge.norm() < 1e-9f) continue;
    const Eigen::Vector2f a = edge.normalized();
    const Eigen::Vector2f b(-a.y(), a.x());
    float min_a = std::numeric_limits<float>::max(), max_a = -min_a, min_b = min_a, max_b = -min_a;
    for (const auto& p : hull) {
      min_a = std::min(min_a, p.dot(a));
      max_a = std::max(max_a, p.dot(a));
      min_b = std::min(min_b, p.dot(b));
      max_b = std::max(max_b, p.dot(b));
    }
    const float area = (max_a - min_a) * (max_b - min_b);
    if (area < best_area) {
      best_area = area;
      best.center = a * (min_a + max_a) / 2 + b * (min_b + max_b) / 2;
      if (max_a - min_a >= max_b - min_b) {
        best.axis = a;
        best.size = Eigen::Vector2f(max_a - min_a, max_b - min_b);
      } else {
        best.axis = b;
        best.size = Eigen::Vector2f(max_b - min_b, max_a - min_a);
      }
    }
  }
  return best;
}

}  // namespace percas::annotators
