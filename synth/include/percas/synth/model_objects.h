#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

#include "percas/cas/triangle_mesh.h"

namespace percas::synth {

// Meshes of solids, centred on the origin, in metres.
TriangleMesh BoxMesh(const Eigen::Vector3d& size, const Eigen::Isometry3d& pose = Eigen::Isometry3d::Identity());
// A cylinder along z, `segments` facets around (48 keep a 5 cm radius
// within 0.11 mm of the true surface).
TriangleMesh CylinderMesh(double radius, double height, int segments = 48,
                          const Eigen::Isometry3d& pose = Eigen::Isometry3d::Identity());

// A model the generator can place: a mesh in its canonical frame (origin at
// the bounding-box centre; axes along the directions most of its surface
// faces, so that a box's faces are axis-aligned; x the longest extent, z the
// shortest). Ground-truth poses take these model
// coordinates to the world or camera.
struct CatalogueModel {
  std::string name;
  std::shared_ptr<const TriangleMesh> mesh;
};

// Re-expresses `mesh` in its canonical frame (see CatalogueModel).
CatalogueModel Canonical(const std::string& name, const TriangleMesh& mesh);

// Compound primitive workpieces, each made of solids that touch without
// overlapping: "l_bracket" (two plates at a right angle), "flanged_shaft"
// (a shaft on a wider flange), "boss_block" (a block with a cylindrical boss
// on top).
std::vector<CatalogueModel> Workpieces();

// A model object in a scene: which model, its colour and its pose.
struct ModelObjectSpec {
  std::string id;  // "m0", "m1", ...
  CatalogueModel model;
  Eigen::Vector3i rgb = Eigen::Vector3i(200, 200, 200);
  Eigen::Isometry3d model_to_world = Eigen::Isometry3d::Identity();
};

// A resting pose on a horizontal surface at height `z`: the model lies on
// one of its bounding-box faces, turned by `yaw`, its footprint centred at
// `xy`. `face` picks one of the six faces (0..5); see RestingFaces.
Eigen::Isometry3d RestingPose(const CatalogueModel& model, int face, double yaw, const Eigen::Vector2d& xy, double z);
// How well a model stands on each face of its bounding box (−x, +x, −y, +y,
// −z, +z): the mesh's area lying in that face, or 0 where that is under 30 %
// of the face (a boss's top, a cylinder's side). The generator picks faces
// in proportion, as a dropped box most often lands on a large face.
std::vector<double> RestingFaces(const CatalogueModel& model);

}  // namespace percas::synth
