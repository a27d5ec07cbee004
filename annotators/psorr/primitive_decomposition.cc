#include "primitive_decomposition.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "point_grid.h"

namespace percas::annotators::psorr {

namespace {


int Parameters(PrimitiveKind kind) { return kind == PrimitiveKind::kPlane ? 4 : 7; }

using Model = PrimitiveModel;

bool IsInlier(const Model& m, const Eigen::Vector3d& p, const Eigen::Vector3d& n, double distance, double cos_max) {
  if (m.kind == PrimitiveKind::kPlane) {
    return std::abs(m.normal.dot(p) + m.d) <= distance && std::abs(m.normal.dot(n)) >= cos_max;
  }
  const Eigen::Vector3d rel = p - m.axis_point;
  const Eigen::Vector3d radial = rel - m.axis.dot(rel) * m.axis;
  const double r = radial.norm();
  if (std::abs(r - m.radius) > distance || r < 1e-9) return false;
  return std::abs((radial / r).dot(n)) >= cos_max;
}

std::vector<int> InliersOf(const Model& m, const std::vector<int>& pool, const std::vector<Eigen::Vector3d>& points,
                           const std::vector<Eigen::Vector3d>& normals, double distance, double cos_max) {
  std::vector<int> out;
  for (int i : pool) {
    if (IsInlier(m, points[static_cast<std::size_t>(i)], normals[static_cast<std::size_t>(i)], distance, cos_max)) out.push_back(i);
  }
  return out;
}

// Least-squares plane through the points, its normal turned towards their normals.
Model FitPlane(const std::vector<int>& idx, const std::vector<Eigen::Vector3d>& points,
               const std::vector<Eigen::Vector3d>& normals) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero(), normal_sum = Eigen::Vector3d::Zero();
  for (int i : idx) mean += points[static_cast<std::size_t>(i)], normal_sum += normals[static_cast<std::size_t>(i)];
  mean /= static_cast<double>(idx.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int i : idx) {
    const Eigen::Vector3d q = points[static_cast<std::size_t>(i)] - mean;
    cov += q * q.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  Model m;
  m.normal = eig.eigenvectors().col(0);
  if (m.normal.dot(normal_sum) < 0) m.normal = -m.normal;
  m.d = -m.normal.dot(mean);
  return m;
}

// Cylinder through two oriented points: the axis is across both normals,
// and the normal lines meet on it.
bool CylinderFrom(const Eigen::Vector3d& p1, const Eigen::Vector3d& n1, const Eigen::Vector3d& p2,
                  const Eigen::Vector3d& n2, const DecomposeOptions& o, Model& m) {
  Eigen::Vector3d axis = n1.cross(n2);
  if (axis.norm() < 0.2) return false;  // nearly parallel normals: no stable axis
  axis.normalize();
  // In the plane across the axis: p1 + t n1 and p2 + s n2 meet at the axis.
  const Eigen::Vector3d u = axis.unitOrthogonal(), v = axis.cross(u);
  const Eigen::Vector2d a(u.dot(p1), v.dot(p1)), b(u.dot(p2), v.dot(p2));
  const Eigen::Vector2d da(u.dot(n1), v.dot(n1)), db(u.dot(n2), v.dot(n2));
  Eigen::Matrix2d A;
  A << da.x(), -db.x(), da.y(), -db.y();
  if (std::abs(A.determinant()) < 1e-9) return false;
  const Eigen::Vector2d ts = A.inverse() * (b - a);
  const Eigen::Vector2d c = a + ts.x() * da;
  const double r1 = (a - c).norm(), r2 = (b - c).norm();
  if (std::abs(r1 - r2) > o.distance || r1 < o.min_radius || r1 > o.max_radius) return false;
  m.kind = PrimitiveKind::kCylinder;
  m.axis = axis;
  m.axis_point = c.x() * u + c.y() * v + axis.dot(p1) * axis;
  m.radius = 0.5 * (r1 + r2);
  return true;
}

std::vector<int> LargestComponent(const std::vector<int>& idx, const std::vector<Eigen::Vector3d>& points, double spacing) {
  std::vector<int> best;
  for (auto& c : ConnectedComponents(idx, points, spacing)) {
    if (c.size() > best.size()) best = std::move(c);
  }
  return best;
}

Primitive MakePrimitive(const Model& m, std::vector<int> inliers, const std::vector<Eigen::Vector3d>& points,
                        std::size_t total, const DecomposeOptions& o) {
  Primitive p;
  static_cast<PrimitiveModel&>(p) = m;
  std::vector<Eigen::Vector3d> pts;
  pts.reserve(inliers.size());
  for (int i : inliers) pts.push_back(points[static_cast<std::size_t>(i)]);
  p.box = m.kind == PrimitiveKind::kPlane ? PlaneBox(pts, m.normal) : CylinderBox(pts, m.axis_point, m.axis, m.radius);
  p.fitness = static_cast<double>(inliers.size()) / static_cast<double>(total) - o.description_weight * Parameters(m.kind);
  p.inliers = std::move(inliers);
  return p;
}

Model ModelOf(const Primitive& p) { return static_cast<const PrimitiveModel&>(p); }

}  // namespace

std::vector<std::vector<int>> ConnectedComponents(const std::vector<int>& idx, const std::vector<Eigen::Vector3d>& points,
                                                  double spacing) {
  std::vector<std::vector<int>> out;
  if (idx.empty()) return out;
  const PointGrid grid(points, idx, spacing);
  std::unordered_map<int, bool> done;
  for (int i : idx) done[i] = false;
  for (int seed : idx) {
    if (done[seed]) continue;
    std::vector<int> component{seed}, stack{seed};
    done[seed] = true;
    while (!stack.empty()) {
      const int i = stack.back();
      stack.pop_back();
      grid.ForNeighbours(points[static_cast<std::size_t>(i)], [&](int j) {
        auto it = done.find(j);
        if (it->second) return;
        if ((points[static_cast<std::size_t>(j)] - points[static_cast<std::size_t>(i)]).squaredNorm() > spacing * spacing) return;
        it->second = true;
        component.push_back(j);
        stack.push_back(j);
      });
    }
    std::sort(component.begin(), component.end());
    out.push_back(std::move(component));
  }
  return out;
}

PrimitiveGraph Decompose(const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals,
                         const DecomposeOptions& o) {
  PrimitiveGraph graph;
  const std::size_t total = points.size();
  if (total == 0 || normals.size() != total) return graph;
  const double cos_max = std::cos(o.max_normal_deviation_deg * std::numbers::pi / 180);
  std::vector<int> pool;
  for (std::size_t i = 0; i < total; ++i) {
    if (points[i].allFinite() && normals[i].allFinite() && normals[i].norm() > 0.5) pool.push_back(static_cast<int>(i));
  }
  std::mt19937_64 rng(o.seed);
  const auto pick = [&](const std::vector<int>& from) {
    return from[std::uniform_int_distribution<std::size_t>(0, from.size() - 1)(rng)];
  };
  const int max_rounds = 200;
  for (int round = 0; round < max_rounds && static_cast<int>(pool.size()) >= o.min_inliers; ++round) {
    // Candidates are scored on a sample of the pool, the winner on all of it.
    std::vector<int> sample = pool;
    if (sample.size() > 3000) {
      std::shuffle(sample.begin(), sample.end(), rng);
      sample.resize(3000);
    }
    const double scale = static_cast<double>(pool.size()) / static_cast<double>(sample.size());
    const PointGrid near(points, sample, 0.05);
    Model best;
    double best_score = -1;
    for (int c = 0; c < o.candidates_per_round; ++c) {
      const int i = pick(sample);
      Model m;
      if (c % 2 == 1 && o.cylinders) {
        // A second oriented point near the first.
        std::vector<int> around;
        near.ForNeighbours(points[static_cast<std::size_t>(i)], [&](int j) { if (j != i) around.push_back(j); });
        if (around.empty()) continue;
        const int j = pick(around);
        if (!CylinderFrom(points[static_cast<std::size_t>(i)], normals[static_cast<std::size_t>(i)],
                          points[static_cast<std::size_t>(j)], normals[static_cast<std::size_t>(j)], o, m)) {
          continue;
        }
      } else {
        m.normal = normals[static_cast<std::size_t>(i)].normalized();
        m.d = -m.normal.dot(points[static_cast<std::size_t>(i)]);
      }
      const double count = scale * static_cast<double>(InliersOf(m, sample, points, normals, o.distance, cos_max).size());
      const double score = count / static_cast<double>(total) - o.description_weight * Parameters(m.kind);
      if (score > best_score) best_score = score, best = m;
    }
    if (best_score < 0) break;
    std::vector<int> inliers = InliersOf(best, pool, points, normals, o.distance, cos_max);
    if (best.kind == PrimitiveKind::kPlane && inliers.size() >= 3) {
      best = FitPlane(inliers, points, normals);
      inliers = InliersOf(best, pool, points, normals, o.distance, cos_max);
    }
    std::vector<int> patch = LargestComponent(inliers, points, o.cluster_distance);
    if (static_cast<int>(patch.size()) < o.min_inliers) {
      // Nothing worth a primitive here: drop the candidate's points from the
      // pool so that later rounds look elsewhere.
      if (patch.empty()) break;
      std::vector<int> rest;
      std::set_difference(pool.begin(), pool.end(), patch.begin(), patch.end(), std::back_inserter(rest));
      pool = std::move(rest);
      continue;
    }
    std::vector<int> rest;
    std::set_difference(pool.begin(), pool.end(), patch.begin(), patch.end(), std::back_inserter(rest));
    pool = std::move(rest);
    graph.primitives.push_back(MakePrimitive(best, std::move(patch), points, total, o));
  }

  // MDL merging: one model for a pair saves its parameters' description;
  // it is worth it while the points the merged model loses cost less.
  while (o.merge) {
    double best_gain = 0;
    int best_a = -1, best_b = -1;
    Model best_model;
    std::vector<int> best_inliers;
    for (std::size_t a = 0; a < graph.primitives.size(); ++a) {
      for (std::size_t b = a + 1; b < graph.primitives.size(); ++b) {
        const Primitive& pa = graph.primitives[a];
        const Primitive& pb = graph.primitives[b];
        if (pa.kind != pb.kind) continue;
        std::vector<int> both = pa.inliers;
        both.insert(both.end(), pb.inliers.begin(), pb.inliers.end());
        std::sort(both.begin(), both.end());
        Model m;
        if (pa.kind == PrimitiveKind::kPlane) {
          if (std::abs(pa.normal.dot(pb.normal)) < cos_max) continue;
          m = FitPlane(both, points, normals);
        } else {
          if (std::abs(pa.axis.dot(pb.axis)) < cos_max || std::abs(pa.radius - pb.radius) > 2 * o.distance) continue;
          m = ModelOf(pa.inliers.size() >= pb.inliers.size() ? pa : pb);
        }
        std::vector<int> kept = InliersOf(m, both, points, normals, o.distance, cos_max);
        const double gain = (static_cast<double>(kept.size()) - static_cast<double>(both.size())) / static_cast<double>(total) +
                            o.description_weight * Parameters(pa.kind);
        if (gain > best_gain) {
          best_gain = gain;
          best_a = static_cast<int>(a);
          best_b = static_cast<int>(b);
          best_model = m;
          best_inliers = std::move(kept);
        }
      }
    }
    if (best_a < 0) break;
    graph.primitives[static_cast<std::size_t>(best_a)] = MakePrimitive(best_model, std::move(best_inliers), points, total, o);
    graph.primitives.erase(graph.primitives.begin() + best_b);
  }

  // Adjacency: primitives with inliers within adjacency_distance.
  std::vector<int> owner(total, -1), all;
  for (std::size_t k = 0; k < graph.primitives.size(); ++k) {
    for (int i : graph.primitives[k].inliers) owner[static_cast<std::size_t>(i)] = static_cast<int>(k), all.push_back(i);
  }
  const PointGrid grid(points, all, o.adjacency_distance);
  std::vector<std::pair<int, int>> edges;
  for (int i : all) {
    grid.ForNeighbours(points[static_cast<std::size_t>(i)], [&](int j) {
      const int a = owner[static_cast<std::size_t>(i)], b = owner[static_cast<std::size_t>(j)];
      if (a < b && (points[static_cast<std::size_t>(i)] - points[static_cast<std::size_t>(j)]).norm() <= o.adjacency_distance) {
        edges.emplace_back(a, b);
      }
    });
  }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  graph.adjacency = std::move(edges);
  return graph;
}

}  // namespace percas::annotators::psorr
