#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "percas/cas/triangle_mesh.h"
#include "recognition.h"

namespace percas::annotators::psorr {

struct OrientedPointSet {
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector3d> normals;  // unit
};

// Resource policy for models: at most 5 m across (objects, in metres) and
// 2 M surface samples; beyond either, sampling is refused with the reason.
inline constexpr double kMaxModelExtent = 5.0;
inline constexpr std::size_t kMaxModelSamples = 2'000'000;

// Samples a triangle mesh with about one point per spacing², area-weighted,
// each with its face's (outward) normal. Throws Error beyond the limits.
OrientedPointSet SampleMesh(const TriangleMesh& mesh, double spacing = 0.004, std::uint64_t seed = 1);
// The same for a Wavefront OBJ file (percas/io/obj_io.h). Throws IoError
// naming the file and line for anything it cannot read.
OrientedPointSet SampleObjMesh(const std::string& path, double spacing = 0.004, std::uint64_t seed = 1);

// One averaged point per spacing-sized cell, in cell order, and with
// `normals` the cell's averaged normal too (cells whose normals cancel out
// are dropped). Points or normals that are not finite are skipped.
OrientedPointSet ThinToCells(const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>* normals,
                             double spacing);

// Oriented points of a model cloud (e.g. a PCD): thinned to one point per
// spacing-sized cell, normals by local plane fits, turned away from the
// cloud's centre.
OrientedPointSet FromModelCloud(const std::vector<Eigen::Vector3d>& points, double spacing = 0.004);

// The model of a file by its extension: .obj meshes, .pcd clouds.
OrientedPointSet LoadModelFile(const std::string& path, double spacing = 0.004);

// A model library file: one BSON document per model (name, oriented points
// as float32 [n, 3] blobs with byte order), written by the type system's
// codec; the table is rebuilt when it is read. Throws Error naming the file.
// Why a model name cannot be used (empty, too long, spaces or control
// characters such as a newline), or "" when it can.
std::string ModelNameProblem(const std::string& name);
// Write and read a model library. Both refuse (IoError naming the file and
// the model) empty, malformed or duplicate names and non-finite points.
void SaveLibrary(const std::string& path, const std::vector<std::pair<std::string, OrientedPointSet>>& models);
std::vector<std::pair<std::string, OrientedPointSet>> LoadLibraryModels(const std::string& path);
ModelLibrary LoadLibrary(const std::string& path, RecognitionOptions options = {});

}  // namespace percas::annotators::psorr
