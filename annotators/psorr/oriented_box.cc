#include "oriented_box.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

namespace percas::annotators::psorr {

namespace {

using Polygon = std::vector<Eigen::Vector3d>;

// Faces of a box as outward-wound polygons.
std::vector<Polygon> Faces(const OrientedBox3& box) {
  const auto c = box.Corners();  // index bits: x (1), y (2), z (4)
  return {{c[0], c[2], c[6], c[4]}, {c[1], c[5], c[7], c[3]}, {c[0], c[4], c[5], c[1]},
          {c[2], c[3], c[7], c[6]}, {c[0], c[1], c[3], c[2]}, {c[4], c[6], c[7], c[5]}};
}

// Keeps the part of a convex polyhedron with n·x <= d; the cut face is
// rebuilt from the points where faces cross the plane. Faces may be wound
// either way: Volume does not depend on it.
std::vector<Polygon> Clip(const std::vector<Polygon>& faces, const Eigen::Vector3d& n, double d) {
  constexpr double kEps = 1e-12;
  std::vector<Polygon> out;
  Polygon cut;
  bool face_on_plane = false;
  const auto add_cut = [&](const Eigen::Vector3d& x) {
    for (const auto& c : cut) {
      if ((c - x).squaredNorm() < 1e-20) return;
    }
    cut.push_back(x);
  };
  for (const Polygon& face : faces) {
    Polygon kept;
    bool all_on = true;
    for (std::size_t i = 0; i < face.size(); ++i) {
      const Eigen::Vector3d& p = face[i];
      const Eigen::Vector3d& q = face[(i + 1) % face.size()];
      const double sp = n.dot(p) - d, sq = n.dot(q) - d;
      all_on &= std::abs(sp) <= kEps;
      if (sp <= kEps) kept.push_back(p);
      if (std::abs(sp) <= kEps) add_cut(p);
      if ((sp < -kEps && sq > kEps) || (sp > kEps && sq < -kEps)) {
        const Eigen::Vector3d x = p + (q - p) * (sp / (sp - sq));
        kept.push_back(x);
        add_cut(x);
      }
    }
    face_on_plane |= all_on;
    if (kept.size() >= 3) out.push_back(std::move(kept));
  }
  // A face already lying on the plane is the cut itself.
  if (cut.size() >= 3 && !face_on_plane) {
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (const auto& p : cut) centroid += p;
    centroid /= static_cast<double>(cut.size());
    const Eigen::Vector3d u = n.unitOrthogonal(), v = n.normalized().cross(u);
    std::sort(cut.begin(), cut.end(), [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
      return std::atan2(v.dot(a - centroid), u.dot(a - centroid)) < std::atan2(v.dot(b - centroid), u.dot(b - centroid));
    });
    out.push_back(std::move(cut));
  }
  return out;
}

// A convex polyhedron's volume as pyramids from an inner point to its faces.
double Volume(const std::vector<Polygon>& faces) {
  Eigen::Vector3d inner = Eigen::Vector3d::Zero();
  std::size_t count = 0;
  for (const Polygon& f : faces) {
    for (const auto& p : f) inner += p, ++count;
  }
  if (count == 0) return 0;
  inner /= static_cast<double>(count);
  double volume = 0;
  for (const Polygon& f : faces) {
    Eigen::Vector3d area = Eigen::Vector3d::Zero();
    for (std::size_t i = 1; i + 1 < f.size(); ++i) area += 0.5 * (f[i] - f[0]).cross(f[i + 1] - f[0]);
    const double a = area.norm();
    if (a < 1e-18) continue;
    volume += a * std::abs((area / a).dot(f[0] - inner)) / 3;
  }
  return volume;
}

// The separating-axis test of two boxes (Gottschalk et al.): a face normal
// of either or a cross product of an edge of each parts them. Much cheaper
// than clipping, and most box pairs a hypothesis brings close are apart.
bool Separated(const OrientedBox3& a, const OrientedBox3& b) {
  const Eigen::Matrix3d r = a.axes.transpose() * b.axes;
  const Eigen::Vector3d t = a.axes.transpose() * (b.center - a.center);
  const Eigen::Matrix3d abs_r = r.cwiseAbs().array() + 1e-12;
  const Eigen::Vector3d& ha = a.half_extent;
  const Eigen::Vector3d& hb = b.half_extent;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(t[i]) > ha[i] + hb.dot(abs_r.row(i))) return true;
  }
  for (int j = 0; j < 3; ++j) {
    if (std::abs(t.dot(r.col(j))) > ha.dot(abs_r.col(j)) + hb[j]) return true;
  }
  for (int i = 0; i < 3; ++i) {
    const int i1 = (i + 1) % 3, i2 = (i + 2) % 3;
    for (int j = 0; j < 3; ++j) {
      const int j1 = (j + 1) % 3, j2 = (j + 2) % 3;
      const double ra = ha[i1] * abs_r(i2, j) + ha[i2] * abs_r(i1, j);
      const double rb = hb[j1] * abs_r(i, j2) + hb[j2] * abs_r(i, j1);
      if (std::abs(t[i2] * r(i1, j) - t[i1] * r(i2, j)) > ra + rb) return true;
    }
  }
  return false;
}

}  // namespace

std::array<Eigen::Vector3d, 8> OrientedBox3::Corners() const {
  std::array<Eigen::Vector3d, 8> c;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d s((i & 1) ? 1 : -1, (i & 2) ? 1 : -1, (i & 4) ? 1 : -1);
    c[static_cast<std::size_t>(i)] = center + axes * s.cwiseProduct(half_extent);
  }
  return c;
}

double IntersectionVolume(const OrientedBox3& a, const OrientedBox3& b) {
  if (Separated(a, b)) return 0;
  // Clipping by a plane that all of the polyhedron lies inside changes
  // nothing: skipped, and a box inside the other is its own volume.
  const auto inside = [](const std::vector<Polygon>& faces, const Eigen::Vector3d& n, double d) {
    for (const Polygon& f : faces) {
      for (const Eigen::Vector3d& p : f) {
        if (n.dot(p) > d) return false;
      }
    }
    return true;
  };
  std::vector<Polygon> faces = Faces(a);
  bool clipped = false;
  for (int k = 0; k < 3 && !faces.empty(); ++k) {
    const Eigen::Vector3d axis = b.axes.col(k);
    const double c = axis.dot(b.center);
    if (!inside(faces, axis, c + b.half_extent[k])) faces = Clip(faces, axis, c + b.half_extent[k]), clipped = true;
    if (!faces.empty() && !inside(faces, -axis, -(c - b.half_extent[k]))) faces = Clip(faces, -axis, -(c - b.half_extent[k])), clipped = true;
  }
  if (!clipped) return a.Volume();
  return faces.size() >= 4 ? Volume(faces) : 0.0;
}

OrientedBox3 PlaneBox(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& normal) {
  OrientedBox3 box;
  if (points.empty()) return box;
  const Eigen::Vector3d n = normal.normalized();
  const Eigen::Vector3d u = n.unitOrthogonal(), v = n.cross(u);
  std::vector<Eigen::Vector2d> flat;
  flat.reserve(points.size());
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& p : points) {
    flat.emplace_back(u.dot(p), v.dot(p));
    lo = std::min(lo, n.dot(p));
    hi = std::max(hi, n.dot(p));
  }
  // Convex hull (monotone chain).
  std::sort(flat.begin(), flat.end(), [](const auto& a, const auto& b) { return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y()); });
  const auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
  };
  std::vector<Eigen::Vector2d> hull(2 * flat.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < flat.size(); ++i) {
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], flat[i]) <= 0) --k;
    hull[k++] = flat[i];
  }
  for (std::size_t i = flat.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cross(hull[k - 2], hull[k - 1], flat[i]) <= 0) --k;
    hull[k++] = flat[i];
  }
  hull.resize(k > 1 ? k - 1 : k);
  // Rotating calipers: the minimum-area rectangle has a side on a hull edge.
  double best_area = std::numeric_limits<double>::infinity();
  Eigen::Vector2d best_dir(1, 0), best_min(0, 0), best_max(0, 0);
  for (std::size_t i = 0; i < std::max<std::size_t>(hull.size(), 1); ++i) {
    Eigen::Vector2d dir = hull.size() >= 2 ? (hull[(i + 1) % hull.size()] - hull[i]) : Eigen::Vector2d(1, 0);
    if (dir.norm() < 1e-12) continue;
    dir.normalize();
    const Eigen::Vector2d perp(-dir.y(), dir.x());
    Eigen::Vector2d mn = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity()), mx = -mn;
    for (const auto& p : hull) {
      const Eigen::Vector2d q(dir.dot(p), perp.dot(p));
      mn = mn.cwiseMin(q);
      mx = mx.cwiseMax(q);
    }
    const double area = (mx - mn).prod();
    if (area < best_area) best_area = area, best_dir = dir, best_min = mn, best_max = mx;
  }
  const Eigen::Vector2d perp(-best_dir.y(), best_dir.x());
  const Eigen::Vector3d a1 = best_dir.x() * u + best_dir.y() * v, a2 = perp.x() * u + perp.y() * v;
  const Eigen::Vector2d mid = (best_min + best_max) / 2;
  box.axes.col(0) = a1;
  box.axes.col(1) = a2;
  box.axes.col(2) = a1.cross(a2);
  box.center = mid.x() * a1 + mid.y() * a2 + 0.5 * (lo + hi) * box.axes.col(2) * box.axes.col(2).dot(n);
  box.half_extent = Eigen::Vector3d((best_max - best_min).x() / 2, (best_max - best_min).y() / 2, (hi - lo) / 2);
  return box;
}

OrientedBox3 CylinderBox(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& axis_point,
                         const Eigen::Vector3d& axis, double radius) {
  OrientedBox3 box;
  const Eigen::Vector3d a = axis.normalized();
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& p : points) {
    lo = std::min(lo, a.dot(p - axis_point));
    hi = std::max(hi, a.dot(p - axis_point));
  }
  if (points.empty()) lo = hi = 0;
  box.axes.col(2) = a;
  box.axes.col(0) = a.unitOrthogonal();
  box.axes.col(1) = a.cross(box.axes.col(0));
  box.center = axis_point + 0.5 * (lo + hi) * a;
  box.half_extent = Eigen::Vector3d(radius, radius, (hi - lo) / 2);
  return box;
}

}  // namespace percas::annotators::psorr
