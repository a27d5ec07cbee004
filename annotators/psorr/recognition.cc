#include "recognition.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <random>
#include <unordered_set>

namespace percas::annotators::psorr {

namespace {

OrientedBox3 Moved(const OrientedBox3& box, const Eigen::Isometry3d& pose) {
  OrientedBox3 out = box;
  out.center = pose * box.center;
  out.axes = pose.linear() * box.axes;
  return out;
}

Eigen::Vector3d Centroid(const Primitive& p) { return p.box.center; }

struct Hypothesis {
  int model = -1;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  double score = 0;        // share of the model explained
  double scene_share = 0;  // share of the scene explained
  double Rank() const { return score + scene_share > 0 ? 2 * score * scene_share / (score + scene_share) : 0; }
};

// The scene's primitives as verification sees them: boxes, and the share
// of the scene's inliers each holds.
struct SceneBoxes {
  std::vector<OrientedBox3> boxes;
  std::vector<double> weights;  // sums to 1
};

// The shares of the boxes' intersection: of the model primitives' volume
// (the paper's score), and of the scene, where each scene box counts by
// how much of it is covered, weighted by its inliers — a box's volume would
// let a spurious fat cylinder of a few dozen points outweigh the faces.
void Verify(const ModelEntry& model, const Eigen::Isometry3d& pose, const SceneBoxes& scene, double thickness, Hypothesis& h) {
  double overlap = 0;
  std::vector<double> covered(scene.boxes.size(), 0.0);
  for (const Primitive& p : model.graph.primitives) {
    const OrientedBox3 moved = Moved(VerificationBox(p, thickness), pose);
    // A cheap reject: boxes whose bounding spheres do not meet.
    const double r = moved.half_extent.norm();
    for (std::size_t k = 0; k < scene.boxes.size(); ++k) {
      const OrientedBox3& s = scene.boxes[k];
      if ((s.center - moved.center).norm() > r + s.half_extent.norm()) continue;
      const double v = IntersectionVolume(moved, s);
      overlap += v;
      covered[k] += v;
    }
  }
  // Scene boxes may overlap each other (a cylinder's and its cap's): the shares are capped at 1.
  h.score = model.primitives_volume > 0 ? std::min(1.0, overlap / model.primitives_volume) : 0;
  h.scene_share = 0;
  for (std::size_t k = 0; k < scene.boxes.size(); ++k) {
    const double volume = scene.boxes[k].Volume();
    if (volume > 0) h.scene_share += scene.weights[k] * std::min(1.0, covered[k] / volume);
  }
}

using PlaneMatch = std::pair<const Primitive*, const Primitive*>;  // (model, scene)
using DirectionPair = std::pair<Eigen::Vector3d, Eigen::Vector3d>;   // (model, scene)

// The rotation that best turns the model directions onto the scene ones
// (Kabsch, reflections excluded). With exactly two pairs their cross
// products count as a third, so that two directions at an angle fix it.
Eigen::Matrix3d AlignDirections(const std::vector<DirectionPair>& pairs) {
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  for (const auto& [m, s] : pairs) h += m * s.transpose();
  if (pairs.size() == 2) h += pairs[0].first.cross(pairs[1].first) * pairs[0].second.cross(pairs[1].second).transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d r = svd.matrixV() * svd.matrixU().transpose();
  if (r.determinant() < 0) {
    Eigen::Matrix3d v = svd.matrixV();
    v.col(2) = -v.col(2);
    r = v * svd.matrixU().transpose();
  }
  return r;
}

// Rotation and translation from matched planes: normals aligned (Kabsch),
// offsets fitted by least squares, anchored to `anchor` where the planes
// leave a direction free; there (along the edge of two faces) the matched
// faces' boxes are centred on each other, which holds for faces seen whole.
Eigen::Isometry3d PoseFromPlanes(const std::vector<PlaneMatch>& matches, const Eigen::Vector3d& anchor) {
  std::vector<DirectionPair> normal_pairs;
  for (const auto& [m, s] : matches) normal_pairs.emplace_back(m->normal, s->normal);
  const Eigen::Matrix3d r = AlignDirections(normal_pairs);
  const double lambda = 1e-3;
  Eigen::Matrix3d a = lambda * Eigen::Matrix3d::Identity();
  Eigen::Vector3d b = lambda * anchor;
  for (const auto& [m, s] : matches) {
    const Eigen::Vector3d q = -m->d * m->normal;  // a point of the model plane
    const double rhs = -s->d - s->normal.dot(r * q);
    a += s->normal * s->normal.transpose();
    b += s->normal * rhs;
  }
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = r;
  Eigen::Vector3d t = a.ldlt().solve(b);
  Eigen::Matrix3d normals = Eigen::Matrix3d::Zero();
  for (const auto& [m, s] : matches) normals += s->normal * s->normal.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(normals);
  for (int k = 0; k < 3; ++k) {
    if (eig.eigenvalues()[k] > 0.1 * eig.eigenvalues().maxCoeff()) continue;
    const Eigen::Vector3d e = eig.eigenvectors().col(k);
    double shift = 0;
    for (const auto& [m, s] : matches) shift += e.dot(s->box.center - (r * m->box.center + t));
    t += e * (shift / static_cast<double>(matches.size()));
  }
  pose.translation() = t;
  return pose;
}

// The pose refitted on every scene plane the hypothesis puts on a model
// plane (normals within 20°, boxes intersecting most).
Eigen::Isometry3d Refine(const ModelEntry& model, const PrimitiveGraph& scene, const Eigen::Isometry3d& pose,
                         double thickness) {
  std::vector<PlaneMatch> matches;
  for (const Primitive& s : scene.primitives) {
    if (s.kind != PrimitiveKind::kPlane) continue;
    const OrientedBox3 sb = VerificationBox(s, thickness);
    const Primitive* best = nullptr;
    double best_volume = 0;
    for (const Primitive& m : model.graph.primitives) {
      if (m.kind != PrimitiveKind::kPlane || (pose.linear() * m.normal).dot(s.normal) < std::cos(20 * std::numbers::pi / 180)) continue;
      const double v = IntersectionVolume(Moved(VerificationBox(m, thickness), pose), sb);
      if (v > best_volume) best_volume = v, best = &m;
    }
    if (best) matches.emplace_back(best, &s);
  }
  if (matches.size() < 2) return pose;
  return PoseFromPlanes(matches, pose.translation());
}

// The share of the scene points (at most 500 of them, evenly) that lie
// within `distance` of a model point at the pose.
double PointShare(const ModelEntry& model, const Eigen::Isometry3d& pose, const std::vector<Eigen::Vector3d>& points,
                  double distance) {
  if (points.empty() || !model.surface) return 0;
  const Eigen::Isometry3d to_model = pose.inverse();
  const std::size_t stride = std::max<std::size_t>(1, points.size() / 500);
  std::size_t near = 0, total = 0;
  for (std::size_t i = 0; i < points.size(); i += stride, ++total) {
    const Eigen::Vector3d q = to_model * points[i];
    bool found = false;
    model.surface->ForNeighbours(q, [&](int j) {
      found = found || (model.points[static_cast<std::size_t>(j)] - q).squaredNorm() <= distance * distance;
    });
    near += found;
  }
  return static_cast<double>(near) / static_cast<double>(total);
}

// The share of the model's points facing the sensor, with a measurement on
// their ray, that lie in front of it by more than `margin`: surfaces the
// pose puts where the sensor saw through.
double FreeSpaceShare(const ModelEntry& model, const Eigen::Isometry3d& pose, const SensorView& seen, double margin) {
  const std::size_t stride = std::max<std::size_t>(1, model.points.size() / 800);
  std::size_t checked = 0, violations = 0;
  for (std::size_t i = 0; i < model.points.size(); i += stride) {
    const Eigen::Vector3d p = pose * model.points[i];
    // Faces turned away, or seen at a grazing angle (where sensors measure
    // nothing and the ray reaches what lies behind), are not checked.
    if (p.z() <= 0 || (pose.linear() * model.normals[i]).dot(p) > -0.3 * p.norm()) continue;
    const double depth = seen.Nearest(p);
    if (depth == 0) continue;
    ++checked;
    violations += depth > p.z() + margin;
  }
  return checked ? static_cast<double>(violations) / static_cast<double>(checked) : 0;
}

// A visible face fits within the model face it shows.
bool FitsWithin(const Primitive& scene, const Primitive& model, const RecognitionOptions& o) {
  const auto sorted = [](const OrientedBox3& b) -> Eigen::Vector2d {
    return Eigen::Vector2d(std::max(b.half_extent.x(), b.half_extent.y()), std::min(b.half_extent.x(), b.half_extent.y())) * 2;
  };
  const Eigen::Vector2d s = sorted(scene.box), m = sorted(model.box);
  return (s.array() <= m.array() * (1 + o.extent_tolerance) + o.extent_margin).all();
}

// The key and its neighbours: ±1 bin in each of the four features.
std::vector<std::uint64_t> NeighbourKeys(std::uint64_t key) {
  const std::uint64_t k = key - 1;
  const long fields[4] = {static_cast<long>(k >> 24), static_cast<long>((k >> 16) & 0xff), static_cast<long>((k >> 8) & 0xff),
                          static_cast<long>(k & 0xff)};
  std::vector<std::uint64_t> out;
  for (int a = -1; a <= 1; ++a) {
    for (int b = -1; b <= 1; ++b) {
      for (int c = -1; c <= 1; ++c) {
        for (int d = -1; d <= 1; ++d) {
          const long f0 = fields[0] + a, f1 = fields[1] + b, f2 = fields[2] + c, f3 = fields[3] + d;
          if (f0 < 0 || f1 < 0 || f2 < 0 || f3 < 0 || f1 > 0xff || f2 > 0xff || f3 > 0xff) continue;
          out.push_back(((static_cast<std::uint64_t>(f0) << 24) | (static_cast<std::uint64_t>(f1) << 16) |
                         (static_cast<std::uint64_t>(f2) << 8) | static_cast<std::uint64_t>(f3)) + 1);
        }
      }
    }
  }
  return out;
}

// Poses that put model cylinder k on scene cylinder c: the axes aligned
// (either way round), the axis lines made one, and along the axis either
// the plane pair (u on a) fixed or, without one, the cylinders' boxes
// centred on each other. What the axis leaves free — a turn about it — is
// fixed by the plane when it lies at an angle to the axis, and tried in
// steps of `turns` otherwise.
void CylinderPoses(const Primitive& c, const Primitive& k, const Primitive* u, const Primitive* a, int turns,
                   std::vector<Eigen::Isometry3d>& out) {
  for (double sign : {1.0, -1.0}) {
    const Eigen::Vector3d model_axis = sign * k.axis;
    std::vector<Eigen::Matrix3d> rotations;
    const bool plane_fixes_turn = u && std::abs(a->normal.dot(k.axis)) < std::cos(15 * std::numbers::pi / 180);
    if (plane_fixes_turn) {
      // The plane's normal and the axis must make the same angle.
      if (std::abs(a->normal.dot(model_axis) - u->normal.dot(c.axis)) > std::sin(12 * std::numbers::pi / 180)) continue;
      rotations.push_back(AlignDirections({{a->normal, u->normal}, {model_axis, c.axis}}));
    } else {
      if (u && a->normal.dot(model_axis) * u->normal.dot(c.axis) < 0) continue;  // a cap faces the other way
      const Eigen::Matrix3d align = Eigen::Quaterniond::FromTwoVectors(model_axis, c.axis).toRotationMatrix();
      for (int t = 0; t < turns; ++t) {
        rotations.push_back(Eigen::AngleAxisd(2 * std::numbers::pi * t / turns, c.axis).toRotationMatrix() * align);
      }
    }
    for (const Eigen::Matrix3d& r : rotations) {
      const Eigen::Vector3d across = (Eigen::Matrix3d::Identity() - c.axis * c.axis.transpose()) * (c.axis_point - r * k.axis_point);
      double along = 0;
      if (u && std::abs(u->normal.dot(c.axis)) > std::sin(15 * std::numbers::pi / 180)) {
        const Eigen::Vector3d q = -a->d * a->normal;  // a point of the model plane
        along = -(u->d + u->normal.dot(r * q + across)) / u->normal.dot(c.axis);
      } else {
        along = c.axis.dot(c.box.center - (r * k.box.center + across));
      }
      Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
      pose.linear() = r;
      pose.translation() = across + along * c.axis;
      out.push_back(pose);
    }
  }
}

bool Adjacent(const PrimitiveGraph& graph, const Primitive& x, const Primitive& y) {
  const int i = static_cast<int>(&x - graph.primitives.data()), j = static_cast<int>(&y - graph.primitives.data());
  const std::pair<int, int> edge(std::min(i, j), std::max(i, j));
  return std::find(graph.adjacency.begin(), graph.adjacency.end(), edge) != graph.adjacency.end();
}

bool CylindersFit(const Primitive& c, const Primitive& k, const RecognitionOptions& o) {
  return std::abs(c.radius - k.radius) <= std::max(0.006, 0.2 * k.radius) &&
         2 * c.box.half_extent.z() <= 2 * k.box.half_extent.z() * (1 + o.extent_tolerance) + o.extent_margin;
}

// The scene's primitives as verification sees them.
SceneBoxes BoxesOf(const PrimitiveGraph& scene, double thickness) {
  SceneBoxes boxes;
  double inliers = 0;
  for (const Primitive& p : scene.primitives) inliers += static_cast<double>(p.inliers.size());
  for (const Primitive& p : scene.primitives) {
    boxes.boxes.push_back(VerificationBox(p, thickness));
    boxes.weights.push_back(inliers > 0 ? static_cast<double>(p.inliers.size()) / inliers : 0);
  }
  return boxes;
}

// One hypothesis per scene plane pair and model plane pair that the hash
// table matches, verified; those that explain something are kept.
void PlanePairHypotheses(const PrimitiveGraph& scene, const ModelLibrary& library, const SceneBoxes& scene_boxes,
                         RecognitionStats& counted, std::vector<Hypothesis>& hypotheses) {
  const auto& o = library.options();
  std::unordered_set<std::uint64_t> seen;  // (model, first, second) per scene pair
  // Unordered scene pairs: (v, u) would find the same model pairs the other
  // way round (the table holds both orders) and so the same poses.
  for (const Primitive& u : scene.primitives) {
    for (const Primitive& v : scene.primitives) {
      if (&v <= &u || u.kind != PrimitiveKind::kPlane || v.kind != PrimitiveKind::kPlane) continue;
      const std::uint64_t key = PairKey(Centroid(u), u.normal, Centroid(v), v.normal, o.feature);
      if (key == 0) continue;
      seen.clear();
      const Eigen::Isometry3d scene_frame = PairFrame(Centroid(u), u.normal, Centroid(v));
      // The neighbouring bins too: measured distances and angles fall on
      // either side of a bin edge (two faces at 90° sit right on one).
      for (std::uint64_t neighbour : NeighbourKeys(key)) {
        const auto* matches = library.Find(neighbour);
        if (!matches) continue;
        counted.matches += matches->size();
        for (const ModelPair& m : *matches) {
          const std::uint64_t id = (static_cast<std::uint64_t>(m.model) << 40) | (static_cast<std::uint64_t>(m.first) << 20) |
                                   static_cast<std::uint64_t>(m.second);
          if (!seen.insert(id).second) continue;
          const ModelEntry& model = library.models()[static_cast<std::size_t>(m.model)];
          const Primitive& a = model.graph.primitives[static_cast<std::size_t>(m.first)];
          const Primitive& b = model.graph.primitives[static_cast<std::size_t>(m.second)];
          if (!FitsWithin(u, a, o) || !FitsWithin(v, b, o)) continue;
          ++counted.hypotheses;
          Hypothesis h;
          h.model = m.model;
          // The sampled pair's frames fix the pose only to within a bin;
          // two planes at an angle fix it to within their noise.
          h.pose = scene_frame * m.frame.inverse();
          if (std::abs(a.normal.dot(b.normal)) < std::cos(15 * std::numbers::pi / 180)) {
            h.pose = PoseFromPlanes({{&a, &u}, {&b, &v}}, h.pose.translation());
          }
          Verify(model, h.pose, scene_boxes, o.box_thickness, h);
          if (h.score > 0) hypotheses.push_back(h);
        }
      }
    }
  }
}

// Cylinders: each scene cylinder on each model cylinder of its radius,
// with a scene plane on a model plane where there is one.
void CylinderHypotheses(const PrimitiveGraph& scene, const ModelLibrary& library, const SceneBoxes& scene_boxes,
                        RecognitionStats& counted, std::vector<Hypothesis>& hypotheses) {
  const auto& o = library.options();
  std::vector<Eigen::Isometry3d> poses;
  for (const Primitive& c : scene.primitives) {
    if (c.kind != PrimitiveKind::kCylinder) continue;
    for (std::size_t mi = 0; mi < library.models().size(); ++mi) {
      const ModelEntry& model = library.models()[mi];
      for (const Primitive& k : model.graph.primitives) {
        if (k.kind != PrimitiveKind::kCylinder || !CylindersFit(c, k, o)) continue;
        poses.clear();
        bool with_plane = false;
        // Only planes next to the cylinder, in the scene's graph and in the model's.
        for (const Primitive& u : scene.primitives) {
          if (u.kind != PrimitiveKind::kPlane || !Adjacent(scene, c, u)) continue;
          for (const Primitive& a : model.graph.primitives) {
            if (a.kind != PrimitiveKind::kPlane || !Adjacent(model.graph, k, a) || !FitsWithin(u, a, o)) continue;
            with_plane = true;
            CylinderPoses(c, k, &u, &a, o.cylinder_turns, poses);
          }
        }
        if (!with_plane) CylinderPoses(c, k, nullptr, nullptr, o.cylinder_turns, poses);
        for (const Eigen::Isometry3d& pose : poses) {
          ++counted.hypotheses;
          ++counted.cylinder_hypotheses;
          Hypothesis h;
          h.model = static_cast<int>(mi);
          h.pose = pose;
          Verify(model, h.pose, scene_boxes, o.box_thickness, h);
          if (h.score > 0) hypotheses.push_back(h);
        }
      }
    }
  }
}

// The best refined_hypotheses, each refined on all the planes it matches
// where that ranks it higher.
void RefineBest(const PrimitiveGraph& scene, const ModelLibrary& library, const SceneBoxes& scene_boxes,
                std::vector<Hypothesis>& hypotheses) {
  const auto& o = library.options();
  const auto by_rank = [](const Hypothesis& x, const Hypothesis& y) { return x.Rank() > y.Rank(); };
  std::sort(hypotheses.begin(), hypotheses.end(), by_rank);
  if (hypotheses.size() > static_cast<std::size_t>(o.refined_hypotheses)) hypotheses.resize(static_cast<std::size_t>(o.refined_hypotheses));
  for (Hypothesis& h : hypotheses) {
    const ModelEntry& model = library.models()[static_cast<std::size_t>(h.model)];
    Hypothesis refined = h;
    refined.pose = Refine(model, scene, h.pose, o.box_thickness);
    Verify(model, refined.pose, scene_boxes, o.box_thickness, refined);
    if (refined.Rank() > h.Rank()) h = refined;
  }
}

// Hypotheses from different plane pairs often refine to one pose: each
// pose is checked once.
std::vector<Hypothesis> DistinctPoses(const std::vector<Hypothesis>& hypotheses) {
  std::vector<Hypothesis> distinct;
  for (const Hypothesis& h : hypotheses) {
    bool known = false;
    for (const Hypothesis& d : distinct) {
      known = known || (d.model == h.model && (d.pose.translation() - h.pose.translation()).norm() < 0.003 &&
                        Eigen::AngleAxisd(d.pose.linear().transpose() * h.pose.linear()).angle() < 2 * std::numbers::pi / 180);
    }
    if (!known) distinct.push_back(h);
  }
  return distinct;
}

std::vector<Recognition> Winners(const std::vector<Hypothesis>& hypotheses, const ModelLibrary& library,
                                 const std::vector<Eigen::Vector3d>* scene_points, const SensorView* view) {
  const auto& o = library.options();
  // With the scene's points, a winner must lie on the model's surface, and
  // the share that does weighs in: of two poses that put the same faces on
  // the same planes (a block upside down), the one that also explains its
  // boss wins.
  std::vector<double> point_share(hypotheses.size(), 1.0), free_space(hypotheses.size(), 0.0);
  for (std::size_t i = 0; i < hypotheses.size(); ++i) {
    const ModelEntry& model = library.models()[static_cast<std::size_t>(hypotheses[i].model)];
    if (scene_points) point_share[i] = PointShare(model, hypotheses[i].pose, *scene_points, o.point_distance);
    if (view) free_space[i] = FreeSpaceShare(model, hypotheses[i].pose, *view, o.free_space_margin);
  }
  std::vector<std::size_t> order(hypotheses.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) {
    return hypotheses[x].Rank() * point_share[x] * (1 - free_space[x]) > hypotheses[y].Rank() * point_share[y] * (1 - free_space[y]);
  });
  // The best hypotheses whose model centres are apart win.
  std::vector<Recognition> out;
  for (std::size_t i : order) {
    const Hypothesis& h = hypotheses[i];
    if (h.score < o.min_score || h.scene_share < o.min_scene_share || point_share[i] < o.min_point_share ||
        free_space[i] > o.max_free_space_share) {
      continue;
    }
    const ModelEntry& model = library.models()[static_cast<std::size_t>(h.model)];
    double radius = 0;
    for (const Primitive& p : model.graph.primitives) radius = std::max(radius, p.box.center.norm() + p.box.half_extent.norm());
    bool apart = true;
    for (const Recognition& r : out) apart &= (r.pose.translation() - h.pose.translation()).norm() > radius;
    if (!apart) continue;
    Recognition r;
    r.model = h.model;
    r.name = model.name;
    r.pose = h.pose;
    r.score = h.score;
    r.scene_share = h.scene_share;
    out.push_back(r);
  }
  return out;
}

}  // namespace

std::vector<Recognition> Recognize(const PrimitiveGraph& scene, const ModelLibrary& library, RecognitionStats* stats,
                                   const std::vector<Eigen::Vector3d>* scene_points, const SensorView* view) {
  const SceneBoxes scene_boxes = BoxesOf(scene, library.options().box_thickness);
  std::vector<Hypothesis> hypotheses;
  RecognitionStats counted;
  const auto start = std::chrono::steady_clock::now();
  PlanePairHypotheses(scene, library, scene_boxes, counted, hypotheses);
  CylinderHypotheses(scene, library, scene_boxes, counted, hypotheses);
  counted.verify_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (stats) *stats = counted;
  RefineBest(scene, library, scene_boxes, hypotheses);
  return Winners(DistinctPoses(hypotheses), library, scene_points, view);
}

}  // namespace percas::annotators::psorr
