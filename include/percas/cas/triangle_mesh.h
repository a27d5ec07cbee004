#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

namespace percas {

// A triangle mesh: model geometry for recognition and the scene generator.
// Triangles wind counter-clockwise seen from outside, so their normals
// (b − a) × (c − a) point out of the solid.
struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> triangles;  // vertex indices

  void Append(const TriangleMesh& part);
  TriangleMesh Transformed(const Eigen::Isometry3d& pose) const;
  double Area() const;
  Eigen::AlignedBox3d Bounds() const;
};

}  // namespace percas
