#include "percas/synth/scene_generator.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>

#include "percas/cas/cas.h"
#include "percas/cas/depth_cloud.h"
#include "percas/error.h"
#include "percas/io/image_io.h"
#include "percas/io/pcd_io.h"

namespace percas::synth {
namespace {


// SplitMix64 with hand-rolled distributions: std:: distributions differ
// between standard libraries, and scenes must be the same everywhere.
class Random {
 public:
  explicit Random(std::uint64_t seed) : state_(seed ^ 0x9e3779b97f4a7c15ULL) {}
  std::uint64_t Next() {
    std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  double Uniform() { return static_cast<double>(Next() >> 11) * (1.0 / 9007199254740992.0); }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  int Integer(int lo, int hi) { return lo + static_cast<int>(Next() % static_cast<std::uint64_t>(hi - lo + 1)); }
  double Normal() {
    const double u1 = std::max(Uniform(), 1e-300), u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }

 private:
  std::uint64_t state_;
};

Rgb BaseColor(ColorName c) {
  switch (c) {
    case ColorName::kRed: return {200, 30, 30};
    case ColorName::kOrange: return {235, 125, 20};
    case ColorName::kYellow: return {225, 210, 40};
    case ColorName::kGreen: return {40, 165, 55};
    case ColorName::kCyan: return {40, 195, 205};
    case ColorName::kBlue: return {30, 60, 205};
    case ColorName::kPurple: return {125, 45, 170};
    case ColorName::kPink: return {235, 120, 175};
    case ColorName::kWhite: return {235, 235, 235};
    case ColorName::kGrey: return {128, 128, 128};
    case ColorName::kBlack: return {28, 28, 28};
  }
  return {0, 0, 0};
}

const Rgb kTableColor{150, 108, 70};
const Rgb kFloorColor{112, 104, 96};

struct Hit {
  double t = std::numeric_limits<double>::infinity();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  std::uint16_t label = 0;
  Rgb color{0, 0, 0};
};

// Axis-aligned box in a local frame (yaw about z), slab method.
void IntersectBox(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& center,
                  const Eigen::Vector3d& half, double yaw, std::uint16_t label, Rgb color, Hit* best) {
  const Eigen::Matrix3d r = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d lo = r.transpose() * (o - center), ld = r.transpose() * d;
  double t_near = -std::numeric_limits<double>::infinity(), t_far = std::numeric_limits<double>::infinity();
  int axis = -1;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(ld[a]) < 1e-12) {
      if (lo[a] < -half[a] || lo[a] > half[a]) return;
      continue;
    }
    double t0 = (-half[a] - lo[a]) / ld[a], t1 = (half[a] - lo[a]) / ld[a];
    if (t0 > t1) std::swap(t0, t1);
    if (t0 > t_near) {
      t_near = t0;
      axis = a;
    }
    t_far = std::min(t_far, t1);
    if (t_near > t_far) return;
  }
  if (t_near <= 1e-6 || t_near >= best->t || axis < 0) return;
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  n[axis] = ld[axis] > 0 ? -1.0 : 1.0;
  *best = Hit{t_near, r * n, label, color};
}

void IntersectCylinder(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector2d& c,
                       double radius, double z0, double z1, std::uint16_t label, Rgb color, Hit* best) {
  const double ox = o.x() - c.x(), oy = o.y() - c.y();
  const double a = d.x() * d.x() + d.y() * d.y();
  const double b = 2 * (ox * d.x() + oy * d.y());
  const double cc = ox * ox + oy * oy - radius * radius;
  const double disc = b * b - 4 * a * cc;
  if (a > 1e-12 && disc >= 0) {
    const double t = (-b - std::sqrt(disc)) / (2 * a);
    const double z = o.z() + t * d.z();
    if (t > 1e-6 && t < best->t && z >= z0 && z <= z1) {
      const Eigen::Vector3d n(ox + t * d.x(), oy + t * d.y(), 0);
      *best = Hit{t, n.normalized(), label, color};
    }
  }
  for (double zc : {z1, z0}) {
    if (std::abs(d.z()) < 1e-12) continue;
    const double t = (zc - o.z()) / d.z();
    if (t <= 1e-6 || t >= best->t) continue;
    const double px = ox + t * d.x(), py = oy + t * d.y();
    if (px * px + py * py <= radius * radius) {
      *best = Hit{t, Eigen::Vector3d(0, 0, zc == z1 ? 1 : -1), label, color};
    }
  }
}

void IntersectSphere(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& c,
                     double radius, std::uint16_t label, Rgb color, Hit* best) {
  const Eigen::Vector3d oc = o - c;
  const double a = d.squaredNorm(), b = 2 * oc.dot(d), cc = oc.squaredNorm() - radius * radius;
  const double disc = b * b - 4 * a * cc;
  if (disc < 0) return;
  const double t = (-b - std::sqrt(disc)) / (2 * a);
  if (t <= 1e-6 || t >= best->t) return;
  *best = Hit{t, (oc + t * d).normalized(), label, color};
}

// The model objects' triangles, depth-buffered: per pixel the nearest hit,
// with t the depth as in the ray caster (camera-frame direction z = 1).
// `silhouettes` gets each object's pixel count with nothing in front.
std::vector<Hit> RasteriseModels(const SceneSpec& spec, std::uint16_t first_label, std::vector<std::int64_t>* silhouettes) {
  const auto& k = spec.intrinsics;
  const std::size_t pixels = static_cast<std::size_t>(k.width) * static_cast<std::size_t>(k.height);
  std::vector<Hit> hits(pixels);
  std::vector<double> own(pixels, std::numeric_limits<double>::infinity());
  std::vector<std::size_t> touched;
  const Eigen::Isometry3d world_to_camera = spec.camera_to_world.inverse();
  const Eigen::Matrix3d camera_to_world = spec.camera_to_world.linear();
  for (std::size_t m = 0; m < spec.models.size(); ++m) {
    const ModelObjectSpec& object = spec.models[m];
    const Eigen::Isometry3d to_camera = world_to_camera * object.model_to_world;
    const auto label = static_cast<std::uint16_t>(first_label + m);
    Rgb color;
    for (int ch = 0; ch < 3; ++ch) color[ch] = static_cast<std::uint8_t>(std::clamp(object.rgb[ch], 0, 255));
    std::vector<Eigen::Vector3d> vertices;
    vertices.reserve(object.model.mesh->vertices.size());
    for (const Eigen::Vector3d& v : object.model.mesh->vertices) vertices.push_back(to_camera * v);
    for (const Eigen::Vector3i& tri : object.model.mesh->triangles) {
      const Eigen::Vector3d& a = vertices[static_cast<std::size_t>(tri[0])];
      const Eigen::Vector3d& b = vertices[static_cast<std::size_t>(tri[1])];
      const Eigen::Vector3d& c = vertices[static_cast<std::size_t>(tri[2])];
      if (std::min({a.z(), b.z(), c.z()}) < 0.05) continue;  // behind or at the lens
      const Eigen::Vector3d e1 = b - a, e2 = c - a;
      const Eigen::Vector3d normal = e1.cross(e2);
      if (normal.norm() < 1e-15) continue;
      double u_lo = 1e18, u_hi = -1e18, v_lo = 1e18, v_hi = -1e18;
      for (const Eigen::Vector3d* p : {&a, &b, &c}) {
        const double u = k.fx * p->x() / p->z() + k.cx, v = k.fy * p->y() / p->z() + k.cy;
        u_lo = std::min(u_lo, u), u_hi = std::max(u_hi, u), v_lo = std::min(v_lo, v), v_hi = std::max(v_hi, v);
      }
      const int u0 = std::max(0, static_cast<int>(std::ceil(u_lo))), u1 = std::min(k.width - 1, static_cast<int>(std::floor(u_hi)));
      const int v0 = std::max(0, static_cast<int>(std::ceil(v_lo))), v1 = std::min(k.height - 1, static_cast<int>(std::floor(v_hi)));
      const Eigen::Vector3d world_normal = camera_to_world * normal.normalized();
      for (int v = v0; v <= v1; ++v) {
        for (int u = u0; u <= u1; ++u) {
          // Möller–Trumbore from the camera centre.
          const Eigen::Vector3d dc((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
          const Eigen::Vector3d pvec = dc.cross(e2);
          const double det = e1.dot(pvec);
          if (std::abs(det) < 1e-15) continue;
          const double inv = 1.0 / det;
          const Eigen::Vector3d tvec = -a;
          const double bu = tvec.dot(pvec) * inv;
          if (bu < 0 || bu > 1) continue;
          const Eigen::Vector3d qvec = tvec.cross(e1);
          const double bv = dc.dot(qvec) * inv;
          if (bv < 0 || bu + bv > 1) continue;
          const double t = e2.dot(qvec) * inv;
          const std::size_t i = static_cast<std::size_t>(v) * static_cast<std::size_t>(k.width) + static_cast<std::size_t>(u);
          if (t <= 0 || t >= own[i]) continue;
          if (!std::isfinite(own[i])) touched.push_back(i);
          own[i] = t;
          if (t < hits[i].t) hits[i] = Hit{t, world_normal, label, color};
        }
      }
    }
    silhouettes->push_back(static_cast<std::int64_t>(touched.size()));
    for (std::size_t i : touched) own[i] = std::numeric_limits<double>::infinity();
    touched.clear();
  }
  return hits;
}

Eigen::Vector3d ObjectCenter(const ObjectSpec& o, double table_height) {
  return Eigen::Vector3d(o.position.x(), o.position.y(), table_height + o.base_height + o.dimensions.z() / 2);
}

Eigen::Isometry3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear().col(0) = x;
  pose.linear().col(1) = y;
  pose.linear().col(2) = z;
  pose.translation() = eye;
  return pose;
}


ObjectSpec RandomObject(Random& rng, bool include_flat) {
  ObjectSpec o;
  const double pick = rng.Uniform();
  const double flat_share = include_flat ? 0.15 : 0.0;
  if (pick < flat_share) {
    o.shape = ShapeName::kFlat;
    o.dimensions = Eigen::Vector3d(rng.Uniform(0.10, 0.25), rng.Uniform(0.05, 0.20), rng.Uniform(0.004, 0.010));
  } else if (pick < flat_share + 0.35) {
    o.shape = ShapeName::kBox;
    o.dimensions = Eigen::Vector3d(rng.Uniform(0.06, 0.22), rng.Uniform(0.06, 0.22), rng.Uniform(0.06, 0.28));
  } else if (pick < flat_share + 0.70) {
    o.shape = ShapeName::kCylinder;
    const double d = rng.Uniform(0.06, 0.13);
    o.dimensions = Eigen::Vector3d(d, d, rng.Uniform(0.08, 0.25));
  } else {
    o.shape = ShapeName::kSphere;
    const double d = rng.Uniform(0.07, 0.16);
    o.dimensions = Eigen::Vector3d(d, d, d);
  }
  o.color = static_cast<ColorName>(rng.Integer(0, 10));
  o.yaw = rng.Uniform(0, std::numbers::pi);
  return o;
}

// Rejection sampling for a free spot on the table (within `half` of its
// centre); false when none was found.
bool PlaceObject(Random& rng, const SceneSpec& spec, const Eigen::Vector2d& half, ObjectSpec& o) {
  for (int attempt = 0; attempt < 60; ++attempt) {
    const Eigen::Vector2d p(rng.Uniform(-half.x(), half.x()), rng.Uniform(-half.y(), half.y()));
    bool free = true;
    for (const auto& other : spec.objects) {
      if (other.id != o.id && (other.position - (spec.table.center + p)).norm() <
                                  FootprintRadius(other) + FootprintRadius(o) + 0.03) {
        free = false;
      }
    }
    if (free) {
      o.position = spec.table.center + p;
      return true;
    }
  }
  return false;
}
// A camera position beyond a random side of the table: along a random
// direction from its centre, between min_margin and max_margin past its
// edge, 45-75 cm above it. Draws yaw, margin, height in that order.
struct TableView {
  Eigen::Vector2d direction;
  Eigen::Vector3d eye;
};
TableView EyeBeyondTable(Random& rng, const TableSpec& table, double min_margin, double max_margin) {
  const double yaw = rng.Uniform(0, 2 * std::numbers::pi);
  const Eigen::Vector2d dir(std::cos(yaw), std::sin(yaw));
  const double to_edge = std::min(table.size.x() / 2 / std::max(std::abs(dir.x()), 1e-6),
                                  table.size.y() / 2 / std::max(std::abs(dir.y()), 1e-6));
  const double distance = to_edge + rng.Uniform(min_margin, max_margin);
  const Eigen::Vector3d eye(table.center.x() + distance * dir.x(), table.center.y() + distance * dir.y(),
                            table.height + rng.Uniform(0.45, 0.75));
  return {dir, eye};
}
}  // namespace


CameraIntrinsics KinectIntrinsics(int width, int height) {
  CameraIntrinsics k;
  k.width = width;
  k.height = height;
  k.fx = k.fy = 525.0 * width / 640.0;
  k.cx = (width - 1) / 2.0;
  k.cy = (height - 1) / 2.0;
  k.depth_scale = 0.001;
  return k;
}

SceneSpec RandomScene(std::uint64_t seed, const GeneratorOptions& options) {
  Random rng(seed);
  SceneSpec spec;
  spec.seed = seed;
  spec.intrinsics = KinectIntrinsics(options.width, options.height);
  spec.table.size = Eigen::Vector2d(rng.Uniform(1.0, 1.6), rng.Uniform(0.6, 1.0));
  spec.table.height = rng.Uniform(0.70, 0.80);

  const int count = rng.Integer(options.min_objects, options.max_objects);
  const Eigen::Vector2d half = spec.table.size / 2 - Eigen::Vector2d::Constant(0.08);
  for (int i = 0; i < count; ++i) {
    ObjectSpec o = RandomObject(rng, options.include_flat);
    o.id = "o" + std::to_string(spec.objects.size());
    if (PlaceObject(rng, spec, half, o)) spec.objects.push_back(o);
  }

  // The camera stands beyond a random side of the table, looking down at it.
  const auto [dir, eye] = EyeBeyondTable(rng, spec.table, 0.25, 0.55);
  const Eigen::Vector3d target(spec.table.center.x() + rng.Uniform(-0.1, 0.1) + 0.2 * dir.x(),
                               spec.table.center.y() + rng.Uniform(-0.1, 0.1) + 0.2 * dir.y(), spec.table.height);
  spec.camera_to_world = LookAt(eye, target);
  return spec;
}

SceneSpec RandomClutterScene(std::uint64_t seed, const ClutterSceneOptions& options) {
  Random rng(seed * 4973 + 5);
  SceneSpec spec;
  spec.seed = seed;
  spec.intrinsics = KinectIntrinsics(options.width, options.height);
  spec.table.size = Eigen::Vector2d(rng.Uniform(1.0, 1.4), rng.Uniform(0.7, 0.9));
  spec.table.height = rng.Uniform(0.70, 0.80);
  auto random_box = [&](double min_side, double max_side, double min_height, double max_height) {
    ObjectSpec o;
    o.shape = ShapeName::kBox;
    o.dimensions = Eigen::Vector3d(rng.Uniform(min_side, max_side), rng.Uniform(min_side, max_side),
                                   rng.Uniform(min_height, max_height));
    return o;
  };
  auto random_can = [&](double min_d, double max_d) {
    ObjectSpec o;
    o.shape = ShapeName::kCylinder;
    const double d = rng.Uniform(min_d, max_d);
    o.dimensions = Eigen::Vector3d(d, d, rng.Uniform(0.08, 0.2));
    return o;
  };
  // Colours far enough apart for a colour split: one of each pair from
  // the warm half of the palette, the other from the cool half.
  const ColorName warm[] = {ColorName::kRed, ColorName::kOrange, ColorName::kYellow, ColorName::kPurple};
  const ColorName cool[] = {ColorName::kGreen, ColorName::kBlue, ColorName::kCyan, ColorName::kWhite};
  const int groups = rng.Integer(options.min_groups, options.max_groups);
  const Eigen::Vector2d half = spec.table.size / 2 - Eigen::Vector2d::Constant(0.2);
  std::vector<Eigen::Vector2d> centres;
  for (int g = 0; g < groups; ++g) {
    Eigen::Vector2d centre;
    bool free = false;
    for (int attempt = 0; attempt < 60 && !free; ++attempt) {
      centre = spec.table.center + Eigen::Vector2d(rng.Uniform(-half.x(), half.x()), rng.Uniform(-half.y(), half.y()));
      free = std::all_of(centres.begin(), centres.end(),
                         [&](const Eigen::Vector2d& c) { return (c - centre).norm() > 0.42; });
    }
    if (!free) break;
    centres.push_back(centre);
    const double yaw = rng.Uniform(0, std::numbers::pi);
    const Eigen::Vector2d axis(std::cos(yaw), std::sin(yaw));
    const int kind = rng.Integer(0, 4);  // 0-2 touching, 3-4 stacked
    ObjectSpec a, b;
    if (kind <= 2) {
      a = kind == 2 ? random_can(0.06, 0.1) : random_box(0.07, 0.16, 0.08, 0.22);
      b = kind == 0 ? random_box(0.07, 0.16, 0.08, 0.22) : random_can(0.06, 0.1);
      a.yaw = b.yaw = yaw;
      // Along the shared axis, a box reaches half its x side, a can its radius.
      const double gap = rng.Uniform(0.0, options.max_gap);
      const double reach = a.dimensions.x() / 2 + b.dimensions.x() / 2 + gap;
      a.position = centre - axis * (reach / 2);
      b.position = centre + axis * (reach / 2);
    } else {
      a = random_box(0.12, 0.2, 0.04, 0.12);
      b = kind == 3 ? random_box(0.07, 0.11, 0.05, 0.15) : random_can(0.06, 0.09);
      a.yaw = yaw;
      b.yaw = yaw + rng.Uniform(-0.3, 0.3);
      a.position = centre;
      b.position = centre + axis * rng.Uniform(-0.02, 0.02);
      b.base_height = a.dimensions.z();
    }
    a.color = warm[rng.Integer(0, 3)];
    b.color = cool[rng.Integer(0, 3)];
    if (rng.Uniform() < 0.5) std::swap(a.color, b.color);
    if (options.printed_share > 0 && rng.Uniform() < options.printed_share) {
      ColorName band = a.color;
      while (band == a.color || band == b.color) band = static_cast<ColorName>(rng.Integer(0, 10));
      (rng.Uniform() < 0.5 ? a : b).band_color = band;
    }
    for (ObjectSpec* o : {&a, &b}) {
      o->id = "o" + std::to_string(spec.objects.size());
      spec.objects.push_back(*o);
    }
  }
  const Eigen::Vector3d eye = EyeBeyondTable(rng, spec.table, 0.2, 0.45).eye;
  spec.camera_to_world = LookAt(eye, Eigen::Vector3d(spec.table.center.x(), spec.table.center.y(), spec.table.height));
  return spec;
}

SceneSpec RandomModelScene(std::uint64_t seed, const std::vector<CatalogueModel>& catalogue,
                           const ModelSceneOptions& options) {
  Random rng(seed * 7727 + 11);
  SceneSpec spec;
  spec.seed = seed;
  spec.intrinsics = KinectIntrinsics(options.width, options.height);
  spec.table.size = Eigen::Vector2d(rng.Uniform(0.9, 1.3), rng.Uniform(0.6, 0.9));
  spec.table.height = rng.Uniform(0.70, 0.80);
  // Objects crowd the middle of the table, where they hide each other.
  const Eigen::Vector2d half = 0.3 * spec.table.size;
  const int model_count = catalogue.empty() ? 0 : rng.Integer(options.min_models, options.max_models);
  for (int n = 0; n < model_count; ++n) {
    ModelObjectSpec m;
    m.id = "m" + std::to_string(spec.models.size());
    m.model = catalogue[static_cast<std::size_t>(rng.Integer(0, static_cast<int>(catalogue.size()) - 1))];
    const std::vector<double> faces = RestingFaces(m.model);
    double pick = rng.Uniform() * (faces[0] + faces[1] + faces[2] + faces[3] + faces[4] + faces[5]);
    int face = 0;
    while (face < 5 && pick > faces[static_cast<std::size_t>(face)]) pick -= faces[static_cast<std::size_t>(face++)];
    const double yaw = rng.Uniform(0, 2 * std::numbers::pi);
    // A stand-in object of the model's footprint keeps others off its place.
    const Eigen::Vector3d extent = m.model.mesh->Transformed(RestingPose(m.model, face, yaw, Eigen::Vector2d::Zero(), 0)).Bounds().sizes();
    ObjectSpec footprint;
    footprint.id = m.id;
    footprint.dimensions = extent;
    if (!PlaceObject(rng, spec, half, footprint)) continue;
    m.model_to_world = RestingPose(m.model, face, yaw, footprint.position, spec.table.height);
    const Rgb base = BaseColor(static_cast<ColorName>(rng.Integer(0, 10)));
    m.rgb = Eigen::Vector3i(base[0], base[1], base[2]);
    spec.objects.push_back(footprint);
    spec.models.push_back(m);
  }
  const int distractors = rng.Integer(options.min_distractors, options.max_distractors);
  for (int n = 0; n < distractors; ++n) {
    ObjectSpec o = RandomObject(rng, false);
    o.id = "o" + std::to_string(spec.objects.size());
    if (PlaceObject(rng, spec, half, o)) spec.objects.push_back(o);
  }
  spec.objects.erase(spec.objects.begin(), spec.objects.begin() + static_cast<std::ptrdiff_t>(spec.models.size()));
  for (std::size_t n = 0; n < spec.objects.size(); ++n) spec.objects[n].id = "o" + std::to_string(n);

  const double yaw = rng.Uniform(0, 2 * std::numbers::pi);
  const Eigen::Vector2d dir(std::cos(yaw), std::sin(yaw));
  const double distance = 0.75 + rng.Uniform(0.0, 0.35);
  const Eigen::Vector3d eye(spec.table.center.x() + distance * dir.x(), spec.table.center.y() + distance * dir.y(),
                            spec.table.height + rng.Uniform(0.3, 0.6));
  const Eigen::Vector3d target(spec.table.center.x() + rng.Uniform(-0.05, 0.05), spec.table.center.y() + rng.Uniform(-0.05, 0.05),
                               spec.table.height + 0.05);
  spec.camera_to_world = LookAt(eye, target);
  return spec;
}

bool InView(const SceneSpec& frame, const Eigen::Vector3d& world_point) {
  const Eigen::Vector3d p = frame.camera_to_world.inverse() * world_point;
  if (p.z() <= 0.1) return false;
  const auto& k = frame.intrinsics;
  const double u = k.fx * p.x() / p.z() + k.cx, v = k.fy * p.y() / p.z() + k.cy;
  return u >= 0 && v >= 0 && u < k.width && v < k.height;
}

// In plain view: wholly inside the image (an object cut by the image
// border may be too small a sliver to be segmented at all) and not hidden
// behind another object: no other object's bounding cylinder crosses the
// line of sight to its centre.
bool InPlainView(const SceneSpec& frame, const ObjectSpec& o) {
  const Eigen::Vector3d centre = ObjectCenter(o, frame.table.height);
  const double radius = FootprintRadius(o);
  for (int k = 0; k < 8; ++k) {
    const double a = k * std::numbers::pi / 4;
    for (const double dz : {-0.5, 0.5}) {
      const Eigen::Vector3d rim = centre + Eigen::Vector3d(radius * std::cos(a), radius * std::sin(a), dz * o.dimensions.z());
      if (!InView(frame, rim)) return false;
    }
  }
  const Eigen::Vector3d eye = frame.camera_to_world.translation();
  for (const auto& other : frame.objects) {
    if (other.id == o.id) continue;
    const double other_radius = FootprintRadius(other);
    const double bottom = frame.table.height + other.base_height, top = bottom + other.dimensions.z();
    for (int k = 1; k < 40; ++k) {
      const Eigen::Vector3d p = eye + (centre - eye) * (k / 40.0);
      if (p.z() >= bottom && p.z() <= top && (p.head<2>() - other.position).norm() < other_radius) return false;
    }
  }
  return true;
}

double FootprintRadius(const ObjectSpec& o) { return 0.5 * std::hypot(o.dimensions.x(), o.dimensions.y()); }

bool LookAlike(const ObjectSpec& a, const ObjectSpec& b) {
  return a.shape == b.shape && a.color == b.color && a.dimensions == b.dimensions && a.band_color == b.band_color;
}

Sequence RandomSequence(std::uint64_t seed, const SequenceOptions& options) {
  Random rng(seed * 104729 + 3);
  SceneSpec world;
  world.intrinsics = KinectIntrinsics(options.width, options.height);
  world.table.size = Eigen::Vector2d(rng.Uniform(1.1, 1.5), rng.Uniform(0.7, 1.0));
  world.table.height = rng.Uniform(0.70, 0.80);
  const Eigen::Vector2d half = world.table.size / 2 - Eigen::Vector2d::Constant(0.08);
  int next_id = 0;
  std::vector<ObjectSpec> taken_away;  // removed objects that may come back
  const double yaw0 = rng.Uniform(0, 2 * std::numbers::pi);
  const double distance = 0.5 * world.table.size.norm() + rng.Uniform(0.15, 0.35);
  const double eye_height = world.table.height + rng.Uniform(0.55, 0.7);
  const double wander_phase = rng.Uniform(0, 2 * std::numbers::pi);
  const auto camera_at = [&](int f) {
    const double yaw = yaw0 + options.orbit * f / std::max(1, options.frames - 1);
    const Eigen::Vector2d dir(std::cos(yaw), std::sin(yaw));
    const Eigen::Vector3d eye(world.table.center.x() + distance * dir.x(), world.table.center.y() + distance * dir.y(),
                              eye_height);
    // The look point swings across the table (two swings per sequence)
    // and towards and away from the camera.
    const double s = 2 * std::numbers::pi * f / std::max(1, options.frames - 1);
    const Eigen::Vector2d across(-dir.y(), dir.x());
    const Eigen::Vector2d look = world.table.center + 0.1 * dir +
                                 options.look_around * (std::sin(2 * s + wander_phase) * across +
                                                        0.5 * std::cos(s + wander_phase) * dir);
    return LookAt(eye, Eigen::Vector3d(look.x(), look.y(), world.table.height));
  };
  // New objects are often look-alikes of one in plain view: the same
  // shape, colour and size, which only position (and history) tells apart.
  // A look-alike of an object out of view or hidden is not staged: whether
  // it was added or the other one moved is then unknowable from the frames.
  // The places objects left while nobody looked (moved or taken away with
  // their place not in plain view), until the camera sees them. Whether an
  // object of the same appearance put there is the one that left (it never
  // did) or another is unknowable from the frames, so none is put there.
  std::vector<ObjectSpec> unseen_left;
  const auto place = [&](ObjectSpec& o) {
    for (int attempt = 0; attempt < 10; ++attempt) {
      if (!PlaceObject(rng, world, half, o)) return false;
      const bool onto_unseen_left = std::any_of(unseen_left.begin(), unseen_left.end(), [&](const ObjectSpec& left) {
        return left.id != o.id && LookAlike(left, o) &&
               (left.position - o.position).norm() < FootprintRadius(left) + FootprintRadius(o);
      });
      if (!onto_unseen_left) return true;
    }
    return false;
  };
  const auto add = [&](const SceneSpec* view) {
    ObjectSpec o = RandomObject(rng, options.include_flat);
    if (!world.objects.empty() && rng.Uniform() < options.look_alike_share) {
      std::vector<const ObjectSpec*> visible;
      for (const auto& other : world.objects) {
        if (!view || InPlainView(*view, other)) visible.push_back(&other);
      }
      if (!visible.empty()) {
        const ObjectSpec& model = *visible[static_cast<std::size_t>(rng.Integer(0, static_cast<int>(visible.size()) - 1))];
        o.shape = model.shape;
        o.color = model.color;
        o.dimensions = model.dimensions;
      }
    }
    o.id = "o" + std::to_string(next_id);
    if (!place(o)) return std::string();
    ++next_id;
    world.objects.push_back(o);
    return o.id;
  };
  Sequence sequence;
  for (int i = 0; i < options.initial_objects; ++i) add(nullptr);

  // Pose noise has its own stream: the same seed gives the same scenes
  // with exact, noisy or no poses.
  Random pose_rng(seed * 15485863 + 7);
  static const char* kKinds[] = {"moved", "added", "removed", "returned"};
  const int kinds = options.returns ? 4 : 3;
  int event = 0;
  for (int f = 0; f < options.frames; ++f) {
    SceneSpec frame = world;
    frame.camera_to_world = camera_at(f);
    if (options.event_every > 0 && f > 0 && f % options.event_every == 0) {
      std::string kind = kKinds[event++ % kinds];
      if (kind == "returned" && taken_away.empty()) kind = "added";
      std::string id;
      bool place_in_view = true;
      if (kind == "added" && next_id < options.max_objects) {
        id = add(&frame);
      } else if (kind == "removed" && world.objects.size() > 2) {
        const auto at = rng.Integer(0, static_cast<int>(world.objects.size()) - 1);
        id = world.objects[static_cast<std::size_t>(at)].id;
        unseen_left.push_back(world.objects[static_cast<std::size_t>(at)]);  // kept unless in plain view, below
        taken_away.push_back(world.objects[static_cast<std::size_t>(at)]);
        world.objects.erase(world.objects.begin() + at);
      } else if (kind == "returned") {
        ObjectSpec back = taken_away.front();
        if (place(back)) {
          back.yaw = rng.Uniform(0, std::numbers::pi);
          taken_away.erase(taken_away.begin());
          world.objects.push_back(back);
          id = back.id;
        }
      } else if (kind == "moved" && !world.objects.empty()) {
        std::vector<std::size_t> candidates;
        if (rng.Uniform() < options.hidden_move_share) {
          for (std::size_t n = 0; n < world.objects.size(); ++n) {
            if (!InView(frame, ObjectCenter(world.objects[n], world.table.height))) candidates.push_back(n);
          }
        }
        if (candidates.empty()) {
          for (std::size_t n = 0; n < world.objects.size(); ++n) candidates.push_back(n);
        }
        ObjectSpec& o = world.objects[candidates[static_cast<std::size_t>(rng.Integer(0, static_cast<int>(candidates.size()) - 1))]];
        ObjectSpec moved = o;
        if (place(moved) && (moved.position - o.position).norm() > 0.15) {
          place_in_view = InView(frame, ObjectCenter(o, world.table.height));
          unseen_left.push_back(o);
          o.position = moved.position;
          o.yaw = rng.Uniform(0, std::numbers::pi);
          id = o.id;
        }
      }
      if (!id.empty()) sequence.events.push_back({f, kind, id, place_in_view});
    }
    frame.objects = world.objects;
    std::erase_if(unseen_left, [&](const ObjectSpec& left) { return InPlainView(frame, left); });  // seen now
    frame.seed = seed * 1000 + static_cast<std::uint64_t>(f);
    std::optional<Eigen::Isometry3d> reported;
    if (options.poses) {
      reported = frame.camera_to_world;
      if (options.pose_noise_mm > 0 || options.pose_noise_deg > 0) {
        const double sigma_t = options.pose_noise_mm / 1000, sigma_r = options.pose_noise_deg * std::numbers::pi / 180;
        const Eigen::Vector3d dt(sigma_t * pose_rng.Normal(), sigma_t * pose_rng.Normal(), sigma_t * pose_rng.Normal());
        const Eigen::Vector3d dr(sigma_r * pose_rng.Normal(), sigma_r * pose_rng.Normal(), sigma_r * pose_rng.Normal());
        Eigen::Isometry3d noise = Eigen::Isometry3d::Identity();
        if (dr.norm() > 0) noise.linear() = Eigen::AngleAxisd(dr.norm(), dr.normalized()).toRotationMatrix();
        noise.translation() = dt;
        reported = *reported * noise;  // about the camera's own centre, in its own axes
      }
    }
    sequence.reported_poses.push_back(reported);
    sequence.frames.push_back(std::move(frame));
  }
  return sequence;
}

std::string SequenceJson(const Sequence& sequence) {
  nlohmann::json events = nlohmann::json::array();
  for (const auto& e : sequence.events) {
    nlohmann::json event = {{"frame", e.frame}, {"kind", e.kind}, {"object", e.object}};
    if (e.kind == "moved") event["place_in_view"] = e.place_in_view;
    events.push_back(std::move(event));
  }
  return nlohmann::json{{"frames", sequence.frames.size()}, {"events", events}}.dump(2) + "\n";
}

RenderedFrame Render(const SceneSpec& spec) {
  const auto& k = spec.intrinsics;
  RenderedFrame frame;
  frame.spec = spec;
  frame.cloud = PointCloud(k.width, k.height);
  auto& colors = frame.cloud.EnableColors();
  frame.color = Image(k.width, k.height, PixelFormat::kRgb8);
  frame.depth = Image(k.width, k.height, PixelFormat::kMono16);
  frame.labels = Image(k.width, k.height, PixelFormat::kMono16);
  Random rng(spec.seed * 7919 + 17);

  const Eigen::Matrix3d r = spec.camera_to_world.linear();
  const Eigen::Vector3d eye = spec.camera_to_world.translation();
  const Eigen::Vector3d light = Eigen::Vector3d(0.3, 0.2, 1.0).normalized();
  const double table_top = spec.table.height;
  std::vector<double> depth_m(static_cast<std::size_t>(k.width) * k.height, 0.0);
  const auto first_model_label = static_cast<std::uint16_t>(kFirstObjectLabel + spec.objects.size());
  std::vector<std::int64_t> silhouettes;
  const std::vector<Hit> model_hits = RasteriseModels(spec, first_model_label, &silhouettes);

  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * k.width + u;
      // With the camera-frame direction's z = 1, the ray parameter is the depth.
      const Eigen::Vector3d dc((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
      const Eigen::Vector3d d = r * dc;
      Hit hit;
      if (d.z() < 0) hit = Hit{-eye.z() / d.z(), Eigen::Vector3d::UnitZ(), kFloorLabel, kFloorColor};
      IntersectBox(eye, d,
                   Eigen::Vector3d(spec.table.center.x(), spec.table.center.y(), table_top - spec.table.thickness / 2),
                   Eigen::Vector3d(spec.table.size.x() / 2, spec.table.size.y() / 2, spec.table.thickness / 2), 0,
                   kTableLabel, kTableColor, &hit);
      for (std::size_t n = 0; n < spec.objects.size(); ++n) {
        const auto& o = spec.objects[n];
        const auto label = static_cast<std::uint16_t>(kFirstObjectLabel + n);
        const Rgb base = BaseColor(o.color);
        switch (o.shape) {
          case ShapeName::kBox:
          case ShapeName::kFlat:
          case ShapeName::kOther:
            IntersectBox(eye, d, ObjectCenter(o, table_top), o.dimensions / 2, o.yaw, label, base, &hit);
            break;
          case ShapeName::kCylinder:
            IntersectCylinder(eye, d, o.position, o.dimensions.x() / 2, table_top + o.base_height,
                              table_top + o.base_height + o.dimensions.z(), label,
                              base, &hit);
            break;
          case ShapeName::kSphere:
            IntersectSphere(eye, d, ObjectCenter(o, table_top), o.dimensions.x() / 2, label, base, &hit);
            break;
        }
      }
      if (hit.label >= kFirstObjectLabel && hit.label < first_model_label) {
        const ObjectSpec& o = spec.objects[hit.label - kFirstObjectLabel];
        if (o.band_color) {
          const double z = (eye + hit.t * d).z() - (table_top + o.base_height);
          if (z > 0.35 * o.dimensions.z() && z < 0.65 * o.dimensions.z()) hit.color = BaseColor(*o.band_color);
        }
      }
      if (model_hits[i].t < hit.t) hit = model_hits[i];
      if (!std::isfinite(hit.t) || hit.t > 4.5) continue;  // beyond the sensor's range

      const double shade = 0.7 + 0.3 * std::max(0.0, hit.normal.dot(light));
      Rgb c;
      for (int ch = 0; ch < 3; ++ch) {
        const double noisy = hit.color[ch] * shade + (spec.noise.enabled ? spec.noise.color_noise * rng.Normal() : 0);
        c[ch] = static_cast<std::uint8_t>(std::clamp(std::lround(noisy), 0L, 255L));
      }
      colors[i] = c;
      for (int ch = 0; ch < 3; ++ch) frame.color.row<std::uint8_t>(v)[3 * u + ch] = c[ch];
      frame.labels.row<std::uint16_t>(v)[u] = hit.label;

      double z = hit.t;
      if (spec.noise.enabled) {
        const double cos_incidence = std::abs(hit.normal.dot(d.normalized()));
        if (cos_incidence < spec.noise.grazing_cos || rng.Uniform() < spec.noise.dropout) continue;
        // Axial noise of a structured-light sensor (Nguyen et al. 2012).
        z += (0.0012 + 0.0019 * (z - 0.4) * (z - 0.4)) * rng.Normal();
      }
      depth_m[i] = std::round(z * 1000.0) / 1000.0;  // millimetre quantisation
    }
  }

  // Structured-light sensors lose depth on the far side of depth edges.
  if (spec.noise.enabled) {
    std::vector<double> edged = depth_m;
    for (int v = 1; v < k.height - 1; ++v) {
      for (int u = 1; u < k.width - 1; ++u) {
        const std::size_t i = static_cast<std::size_t>(v) * k.width + u;
        if (depth_m[i] == 0) continue;
        for (std::size_t j : {i - 1, i + 1, i - static_cast<std::size_t>(k.width), i + static_cast<std::size_t>(k.width)}) {
          if (depth_m[j] > 0 && depth_m[i] - depth_m[j] > 0.04 && rng.Uniform() < 0.5) edged[i] = 0;
        }
      }
    }
    depth_m.swap(edged);
  }

  for (std::size_t n = 0; n < spec.objects.size(); ++n) {
    ObjectTruth truth;
    truth.spec = spec.objects[n];
    truth.label = static_cast<std::uint16_t>(kFirstObjectLabel + n);
    truth.box_volume_litres = truth.spec.dimensions.prod() * 1000.0;
    truth.size = SizeOfVolume(truth.box_volume_litres);  // the GeometryAnnotator's classes
    truth.center_world = ObjectCenter(truth.spec, table_top);
    truth.center_camera = spec.camera_to_world.inverse() * truth.center_world;
    frame.objects.push_back(truth);
  }
  for (std::size_t m = 0; m < spec.models.size(); ++m) {
    ModelTruth truth;
    truth.spec = spec.models[m];
    truth.model_to_camera = spec.camera_to_world.inverse() * truth.spec.model_to_world;
    truth.label = static_cast<std::uint16_t>(first_model_label + m);
    truth.silhouette_pixels = silhouettes[m];
    frame.models.push_back(truth);
  }
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * k.width + u;
      if (depth_m[i] > 0) frame.depth.row<std::uint16_t>(v)[u] = static_cast<std::uint16_t>(std::lround(depth_m[i] * 1000.0));
    }
  }
  // The cloud is the depth image back-projected exactly as the RGB-D source
  // and the memory codec do it, so the PCD and RGB-D views of a frame agree.
  frame.cloud.positions() = std::move(CloudFromDepth(frame.depth, k).positions());
  std::vector<Eigen::Vector3d> sums(spec.objects.size(), Eigen::Vector3d::Zero());
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * k.width + u;
      if (depth_m[i] <= 0) continue;
      const Eigen::Vector3f& p = frame.cloud.positions()[i];
      const auto label = frame.labels.row<std::uint16_t>(v)[u];
      if (label >= first_model_label) {
        ++frame.models[label - first_model_label].visible_points;
      } else if (label >= kFirstObjectLabel) {
        auto& truth = frame.objects[label - kFirstObjectLabel];
        ++truth.visible_points;
        sums[label - kFirstObjectLabel] += p.cast<double>();
      }
    }
  }
  for (ModelTruth& m : frame.models) {
    if (m.silhouette_pixels > 0) m.visible_fraction = static_cast<double>(m.visible_points) / static_cast<double>(m.silhouette_pixels);
  }
  for (std::size_t n = 0; n < frame.objects.size(); ++n) {
    if (frame.objects[n].visible_points > 0) {
      frame.objects[n].visible_centroid_camera = sums[n] / static_cast<double>(frame.objects[n].visible_points);
    }
  }
  return frame;
}

}  // namespace percas::synth
