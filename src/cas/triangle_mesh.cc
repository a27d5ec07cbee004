#include "percas/cas/triangle_mesh.h"

namespace percas {

void TriangleMesh::Append(const TriangleMesh& part) {
  const int offset = static_cast<int>(vertices.size());
  vertices.insert(vertices.end(), part.vertices.begin(), part.vertices.end());
  for (const Eigen::Vector3i& t : part.triangles) triangles.push_back(t + Eigen::Vector3i::Constant(offset));
}

TriangleMesh TriangleMesh::Transformed(const Eigen::Isometry3d& pose) const {
  TriangleMesh out = *this;
  for (Eigen::Vector3d& v : out.vertices) v = pose * v;
  return out;
}

double TriangleMesh::Area() const {
  double area = 0;
  for (const Eigen::Vector3i& t : triangles) {
    const Eigen::Vector3d& a = vertices[static_cast<std::size_t>(t[0])];
    area += 0.5 * (vertices[static_cast<std::size_t>(t[1])] - a).cross(vertices[static_cast<std::size_t>(t[2])] - a).norm();
  }
  return area;
}

Eigen::AlignedBox3d TriangleMesh::Bounds() const {
  Eigen::AlignedBox3d box;
  for (const Eigen::Vector3d& v : vertices) box.extend(v);
  return box;
}

}  // namespace percas
