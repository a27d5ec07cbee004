// PSORR's model inputs on hostile files: a model library (concatenated BSON
// models) and a mesh given to `percas model add` (sampled into points, with
// the work bounded by the mesh's size).
#include "fuzz_support.h"
#include "psorr/model_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace percas;
  using namespace percas::annotators::psorr;
  const auto parts = fuzz::SplitParts(data, size, 2);
  const std::string library = fuzz::WriteScratch("library.psorr", reinterpret_cast<const std::uint8_t*>(parts[0].data()),
                                                 parts[0].size());
  fuzz::RefusedCleanly(library, [&] {
    const auto models = LoadLibraryModels(library);
    // Indexing a library for recognition is seconds of work on a big one:
    // done on small ones, where what it computes from the points (grid
    // cells, primitives) is fuzzed as well.
    std::size_t points = 0;
    for (const auto& [name, set] : models) points += set.points.size();
    if (points <= 4000) (void)LoadLibrary(library);
  });
  if (!parts[1].empty()) {
    const std::string mesh = fuzz::WriteScratch("model.obj", reinterpret_cast<const std::uint8_t*>(parts[1].data()),
                                                parts[1].size());
    fuzz::RefusedCleanly(mesh, [&] {
      // A 2 cm spacing (not the default 4 mm): the same reading and limits
      // at a twenty-fifth of the sampling work per input.
      const OrientedPointSet set = LoadModelFile(mesh, 0.02);
      if (set.points.size() != set.normals.size()) std::abort();
    });
  }
  return 0;
}
