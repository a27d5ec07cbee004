#pragma once

#include <string>

#include "percas/cas/triangle_mesh.h"

namespace percas {

// Reads the geometry of a Wavefront OBJ file: `v` and `f` records (any
// polygon is fanned into triangles; "7", "7/2", "7//5" and negative
// indices are understood; materials, textures and normals are ignored).
// Throws IoError naming the file and line.
TriangleMesh ReadObj(const std::string& path);

// Writes `v` and `f` records. Throws IoError naming the file.
void WriteObj(const std::string& path, const TriangleMesh& mesh);

}  // namespace percas
