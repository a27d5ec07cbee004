#include "percas/io/obj_io.h"

#include <charconv>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "percas/error.h"
#include "percas/io/file_limits.h"

namespace percas {

TriangleMesh ReadObj(const std::string& path) {
  RequireFileAtMost(path, kMaxObjFileBytes, "OBJ mesh");
  std::ifstream in(path);
  if (!in) throw IoError(path + ": cannot open the mesh");
  TriangleMesh mesh;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    std::istringstream s(line);
    std::string tag;
    s >> tag;
    if (tag == "v") {
      Eigen::Vector3d v;
      if (!(s >> v.x() >> v.y() >> v.z()) || !v.allFinite()) {
        throw IoError(path + ":" + std::to_string(number) + ": a vertex needs three finite numbers x y z");
      }
      mesh.vertices.push_back(v);
    } else if (tag == "f") {
      std::vector<int> face;
      std::string item;
      while (s >> item) {
        // "7", "7/2" and "7/2/5" all start with the vertex; the whole number
        // is read, so 4294967297 is not vertex 1 (atoi wrapped it).
        const std::string vertex = item.substr(0, item.find('/'));
        long long index = 0;
        const auto [end, ec] = std::from_chars(vertex.data(), vertex.data() + vertex.size(), index);
        const bool whole = ec == std::errc() && end == vertex.data() + vertex.size();
        const long long count = static_cast<long long>(mesh.vertices.size());
        const long long resolved = index < 0 ? count + index : index - 1;
        if (!whole || index == 0 || resolved < 0 || resolved >= count) {
          throw IoError(path + ":" + std::to_string(number) + ": face vertex '" + item + "' does not exist");
        }
        face.push_back(static_cast<int>(resolved));
      }
      if (face.size() < 3) throw IoError(path + ":" + std::to_string(number) + ": a face needs at least 3 vertices");
      for (std::size_t k = 1; k + 1 < face.size(); ++k) mesh.triangles.emplace_back(face[0], face[k], face[k + 1]);
    }
  }
  if (in.bad()) throw IoError(path + ": read error");
  if (mesh.triangles.empty()) throw IoError(path + ": no faces");
  return mesh;
}

void WriteObj(const std::string& path, const TriangleMesh& mesh) {
  std::ofstream out(path);
  if (!out) throw IoError(path + ": cannot create");
  out.precision(9);
  out << "# written by percas\n";
  for (const Eigen::Vector3d& v : mesh.vertices) out << "v " << v.x() << " " << v.y() << " " << v.z() << "\n";
  for (const Eigen::Vector3i& t : mesh.triangles) out << "f " << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << "\n";
  out.close();
  if (!out) throw IoError(path + ": cannot write");
}

}  // namespace percas
