#include "percas/synth/model_objects.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace percas::synth {
namespace {


void AddQuad(TriangleMesh& m, int a, int b, int c, int d) {
  m.triangles.emplace_back(a, b, c);
  m.triangles.emplace_back(a, c, d);
}

}  // namespace

TriangleMesh BoxMesh(const Eigen::Vector3d& size, const Eigen::Isometry3d& pose) {
  TriangleMesh m;
  const Eigen::Vector3d h = size / 2;
  for (int i = 0; i < 8; ++i) {
    m.vertices.push_back(pose * Eigen::Vector3d((i & 1) ? h.x() : -h.x(), (i & 2) ? h.y() : -h.y(), (i & 4) ? h.z() : -h.z()));
  }
  // Counter-clockwise seen from outside.
  AddQuad(m, 0, 2, 3, 1);  // −z
  AddQuad(m, 4, 5, 7, 6);  // +z
  AddQuad(m, 0, 1, 5, 4);  // −y
  AddQuad(m, 2, 6, 7, 3);  // +y
  AddQuad(m, 0, 4, 6, 2);  // −x
  AddQuad(m, 1, 3, 7, 5);  // +x
  return m;
}

TriangleMesh CylinderMesh(double radius, double height, int segments, const Eigen::Isometry3d& pose) {
  TriangleMesh m;
  const double h = height / 2;
  for (int k = 0; k < segments; ++k) {
    const double a = 2 * std::numbers::pi * k / segments;
    m.vertices.push_back(pose * Eigen::Vector3d(radius * std::cos(a), radius * std::sin(a), -h));
    m.vertices.push_back(pose * Eigen::Vector3d(radius * std::cos(a), radius * std::sin(a), h));
  }
  const int bottom = static_cast<int>(m.vertices.size());
  m.vertices.push_back(pose * Eigen::Vector3d(0, 0, -h));
  m.vertices.push_back(pose * Eigen::Vector3d(0, 0, h));
  for (int k = 0; k < segments; ++k) {
    const int b0 = 2 * k, t0 = 2 * k + 1, b1 = 2 * ((k + 1) % segments), t1 = b1 + 1;
    AddQuad(m, b0, b1, t1, t0);
    m.triangles.emplace_back(bottom, b1, b0);
    m.triangles.emplace_back(bottom + 1, t0, t1);
  }
  return m;
}

namespace {

// The direction (up to sign) that most of the surface's area faces, among
// `candidates`, refined to the area-weighted mean normal of its 15° cone;
// directions not within 15° of perpendicular to `across` are skipped.
Eigen::Vector3d DominantNormal(const std::vector<Eigen::Vector3d>& normals, const std::vector<double>& areas,
                               const std::vector<std::size_t>& candidates, const Eigen::Vector3d* across) {
  const double cone = std::cos(15 * std::numbers::pi / 180), perpendicular = std::sin(15 * std::numbers::pi / 180);
  double best = -1;
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();
  for (std::size_t c : candidates) {
    if (across && std::abs(normals[c].dot(*across)) > perpendicular) continue;
    double area = 0;
    for (std::size_t i = 0; i < normals.size(); ++i) area += std::abs(normals[i].dot(normals[c])) > cone ? areas[i] : 0;
    if (area > best) best = area, axis = normals[c];
  }
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < normals.size(); ++i) {
    const double d = normals[i].dot(axis);
    if (std::abs(d) > cone) mean += (d > 0 ? 1.0 : -1.0) * areas[i] * normals[i];
  }
  if (mean.norm() > 0) axis = mean.normalized();
  if (across) axis = (axis - axis.dot(*across) * *across).normalized();
  return axis;
}

}  // namespace

CatalogueModel Canonical(const std::string& name, const TriangleMesh& mesh) {
  // The axes are the directions most of the surface faces: a box's faces
  // whatever its triangulation, and a cylinder's axis (its caps), where the
  // principal axes of an L-shaped part would be tilted.
  std::vector<Eigen::Vector3d> normals;
  std::vector<double> areas;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3d& a = mesh.vertices[static_cast<std::size_t>(t[0])];
    const Eigen::Vector3d n = (mesh.vertices[static_cast<std::size_t>(t[1])] - a).cross(mesh.vertices[static_cast<std::size_t>(t[2])] - a);
    if (n.norm() < 1e-15) continue;
    normals.push_back(n.normalized());
    areas.push_back(0.5 * n.norm());
  }
  Eigen::Isometry3d to_canonical = Eigen::Isometry3d::Identity();
  if (!normals.empty()) {
    // The largest faces are the candidates: a thousand of them is plenty.
    std::vector<std::size_t> order(normals.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    const std::size_t keep = std::min<std::size_t>(order.size(), 1000);
    std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(keep), order.end(),
                      [&](std::size_t x, std::size_t y) { return areas[x] > areas[y]; });
    order.resize(keep);
    const Eigen::Vector3d first = DominantNormal(normals, areas, order, nullptr);
    Eigen::Vector3d second = DominantNormal(normals, areas, order, &first);
    if (!second.allFinite() || second.norm() < 0.5) second = first.unitOrthogonal();
    Eigen::Matrix3d axes;
    axes << first, second, first.cross(second);
    // Longest extent along x, shortest along z.
    const Eigen::Vector3d extent = mesh.Transformed(Eigen::Isometry3d(Eigen::Matrix3d(axes.transpose()))).Bounds().sizes();
    int by_size[3] = {0, 1, 2};
    std::sort(by_size, by_size + 3, [&](int x, int y) { return extent[x] > extent[y]; });
    Eigen::Matrix3d sorted;
    sorted << axes.col(by_size[0]), axes.col(by_size[1]), axes.col(by_size[2]);
    if (sorted.determinant() < 0) sorted.col(2) = -sorted.col(2);
    to_canonical.linear() = sorted.transpose();
  }
  TriangleMesh rotated = mesh.Transformed(to_canonical);
  const Eigen::Vector3d center = rotated.Bounds().center();
  for (Eigen::Vector3d& v : rotated.vertices) v -= center;
  return CatalogueModel{name, std::make_shared<const TriangleMesh>(std::move(rotated))};
}

std::vector<CatalogueModel> Workpieces() {
  std::vector<CatalogueModel> out;
  const auto at = [](double x, double y, double z) {
    Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
    p.translation() = Eigen::Vector3d(x, y, z);
    return p;
  };
  {
    // A base plate 16 × 8 × 2 cm and an upright plate 2 × 8 × 10 cm standing on one end.
    TriangleMesh m = BoxMesh({0.16, 0.08, 0.02}, at(0, 0, 0.01));
    m.Append(BoxMesh({0.02, 0.08, 0.10}, at(-0.07, 0, 0.07)));
    out.push_back(Canonical("l_bracket", m));
  }
  {
    // A flange of radius 6 cm, 2.5 cm thick, under a shaft of radius 2.5 cm, 12 cm long.
    TriangleMesh m = CylinderMesh(0.06, 0.025, 48, at(0, 0, 0.0125));
    m.Append(CylinderMesh(0.025, 0.12, 48, at(0, 0, 0.085)));
    out.push_back(Canonical("flanged_shaft", m));
  }
  {
    // A block 14 × 10 × 6 cm with a boss of radius 2.5 cm, 4 cm high, off centre on top.
    TriangleMesh m = BoxMesh({0.14, 0.10, 0.06}, at(0, 0, 0.03));
    m.Append(CylinderMesh(0.025, 0.04, 48, at(0.03, 0, 0.08)));
    out.push_back(Canonical("boss_block", m));
  }
  return out;
}

std::vector<double> RestingFaces(const CatalogueModel& model) {
  // The mesh's own area in each face of its bounding box, facing out of it:
  // what the model stands on. Faces it touches in too small a part (a
  // boss's top, a cylinder's side) are no support.
  const Eigen::AlignedBox3d bounds = model.mesh->Bounds();
  const Eigen::Vector3d e = bounds.sizes();
  const double face_area[3] = {e.y() * e.z(), e.x() * e.z(), e.x() * e.y()};
  std::vector<double> support(6, 0.0);
  const TriangleMesh& m = *model.mesh;
  for (const Eigen::Vector3i& t : m.triangles) {
    const Eigen::Vector3d& a = m.vertices[static_cast<std::size_t>(t[0])];
    const Eigen::Vector3d& b = m.vertices[static_cast<std::size_t>(t[1])];
    const Eigen::Vector3d& c = m.vertices[static_cast<std::size_t>(t[2])];
    const Eigen::Vector3d n = (b - a).cross(c - a);
    if (n.norm() < 1e-15) continue;
    for (int face = 0; face < 6; ++face) {
      const int axis = face / 2;
      const double sign = face % 2 == 0 ? -1.0 : 1.0;
      const double plane = face % 2 == 0 ? bounds.min()[axis] : bounds.max()[axis];
      if (sign * n[axis] / n.norm() < 0.99) continue;
      if (std::max({std::abs(a[axis] - plane), std::abs(b[axis] - plane), std::abs(c[axis] - plane)}) > 0.001) continue;
      support[static_cast<std::size_t>(face)] += 0.5 * n.norm();
    }
  }
  for (int face = 0; face < 6; ++face) {
    if (support[static_cast<std::size_t>(face)] < 0.3 * face_area[face / 2]) support[static_cast<std::size_t>(face)] = 0;
  }
  // A freeform model touches no face flat: any face then, by its area.
  if (std::all_of(support.begin(), support.end(), [](double x) { return x == 0; })) {
    for (int face = 0; face < 6; ++face) support[static_cast<std::size_t>(face)] = face_area[face / 2];
  }
  return support;
}

Eigen::Isometry3d RestingPose(const CatalogueModel& model, int face, double yaw, const Eigen::Vector2d& xy, double z) {
  // The rotation taking the face's outward normal to −z.
  Eigen::Vector3d down = Eigen::Vector3d::Zero();
  down[face / 2] = (face % 2 == 0) ? -1.0 : 1.0;
  const Eigen::Quaterniond settle = Eigen::Quaterniond::FromTwoVectors(down, -Eigen::Vector3d::UnitZ());
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * settle).toRotationMatrix();
  const Eigen::AlignedBox3d bounds = model.mesh->Transformed(pose).Bounds();
  pose.translation() = Eigen::Vector3d(xy.x() - bounds.center().x(), xy.y() - bounds.center().y(), z - bounds.min().z());
  return pose;
}

}  // namespace percas::synth
