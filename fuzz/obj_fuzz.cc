// The OBJ mesh reader on hostile files.
#include "fuzz_support.h"
#include "percas/io/obj_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace percas;
  const std::string path = fuzz::WriteScratch("input.obj", data, size);
  fuzz::RefusedCleanly(path, [&] {
    const TriangleMesh mesh = ReadObj(path);
    for (const auto& t : mesh.triangles) {
      for (int i = 0; i < 3; ++i) {
        if (t[i] < 0 || static_cast<std::size_t>(t[i]) >= mesh.vertices.size()) {
          std::fprintf(stderr, "%s: triangle index %d of %zu vertices\n", path.c_str(), t[i], mesh.vertices.size());
          std::abort();
        }
      }
    }
  });
  return 0;
}
