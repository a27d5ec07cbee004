#include "model_library.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

namespace percas::annotators::psorr {
namespace {

double Angle(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.dot(b), -1.0, 1.0));
}

}  // namespace

OrientedBox3 VerificationBox(const Primitive& p, double thickness) {
  OrientedBox3 box = p.box;
  if (p.kind == PrimitiveKind::kPlane) box.half_extent.z() = std::max(box.half_extent.z(), thickness / 2);
  return box;
}

std::uint64_t PairKey(const Eigen::Vector3d& pu, const Eigen::Vector3d& nu, const Eigen::Vector3d& pv,
                      const Eigen::Vector3d& nv, const PairFeatureOptions& o) {
  const Eigen::Vector3d d = pv - pu;
  const double distance = d.norm();
  if (distance < 1e-6) return 0;
  const Eigen::Vector3d dir = d / distance;
  const double step = o.angle_step_deg * std::numbers::pi / 180;
  const auto bin = [](double x, double s) { return static_cast<std::uint64_t>(std::floor(x / s)) & 0xff; };
  const std::uint64_t dist_bin = static_cast<std::uint64_t>(std::floor(distance / o.distance_step)) & 0xffff;
  return ((dist_bin << 24) | (bin(Angle(nu, nv), step) << 16) | (bin(Angle(nu, dir), step) << 8) | bin(Angle(nv, -dir), step)) + 1;
}

Eigen::Isometry3d PairFrame(const Eigen::Vector3d& pu, const Eigen::Vector3d& nu, const Eigen::Vector3d& pv) {
  const Eigen::Vector3d x = nu.normalized();
  Eigen::Vector3d y = (pv - pu) - (pv - pu).dot(x) * x;
  if (y.norm() < 1e-9) y = x.unitOrthogonal();
  y.normalize();
  Eigen::Isometry3d f = Eigen::Isometry3d::Identity();
  f.linear().col(0) = x;
  f.linear().col(1) = y;
  f.linear().col(2) = x.cross(y);
  f.translation() = pu;
  return f;
}

int ModelLibrary::Add(const std::string& name, const std::vector<Eigen::Vector3d>& points,
                      const std::vector<Eigen::Vector3d>& normals) {
  ModelEntry entry;
  entry.name = name;
  entry.graph = Decompose(points, normals, options_.decompose);
  for (const Primitive& p : entry.graph.primitives) entry.primitives_volume += VerificationBox(p, options_.box_thickness).Volume();
  entry.points = points;
  entry.normals = normals;
  std::vector<int> all(points.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  entry.surface = std::make_shared<const PointGrid>(entry.points, all, options_.point_distance);
  const int index = static_cast<int>(models_.size());
  std::mt19937_64 rng(options_.seed + static_cast<std::uint64_t>(index));
  const auto& prims = entry.graph.primitives;
  for (std::size_t ia = 0; ia < prims.size(); ++ia) {
    for (std::size_t ib = 0; ib < prims.size(); ++ib) {
      const Primitive& a = prims[ia];
      const Primitive& b = prims[ib];
      if (ia == ib || a.kind != PrimitiveKind::kPlane || b.kind != PrimitiveKind::kPlane) continue;
      std::uniform_int_distribution<std::size_t> ua(0, a.inliers.size() - 1), ub(0, b.inliers.size() - 1);
      for (int k = 0; k < options_.pairs_per_primitive_pair; ++k) {
        const Eigen::Vector3d& pu = points[static_cast<std::size_t>(a.inliers[ua(rng)])];
        const Eigen::Vector3d& pv = points[static_cast<std::size_t>(b.inliers[ub(rng)])];
        const std::uint64_t key = PairKey(pu, a.normal, pv, b.normal, options_.feature);
        if (key == 0) continue;
        table_[key].push_back({index, static_cast<int>(ia), static_cast<int>(ib), PairFrame(pu, a.normal, pv)});
        ++pairs_;
      }
    }
  }
  models_.push_back(std::move(entry));
  return index;
}

const std::vector<ModelPair>* ModelLibrary::Find(std::uint64_t key) const {
  const auto it = table_.find(key);
  return it == table_.end() ? nullptr : &it->second;
}

}  // namespace percas::annotators::psorr
