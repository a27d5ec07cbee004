#include <cstdio>
#include <filesystem>

#include "commands.h"
#include "psorr/model_io.h"
#include "percas/error.h"

namespace percas::cli {
namespace psorr = annotators::psorr;

namespace {

struct PrimitiveCounts {
  int planes = 0, cylinders = 0;
};

PrimitiveCounts CountPrimitives(const psorr::PrimitiveGraph& graph) {
  PrimitiveCounts c;
  for (const auto& p : graph.primitives) (p.kind == psorr::PrimitiveKind::kPlane ? c.planes : c.cylinders)++;
  return c;
}

}  // namespace

int Model(const ModelArguments& args) {
  namespace fs = std::filesystem;
  std::vector<std::pair<std::string, psorr::OrientedPointSet>> models;
  if (fs::exists(args.library)) models = psorr::LoadLibraryModels(args.library);
  if (args.action == "add") {
    if (const auto problem = psorr::ModelNameProblem(args.name); !problem.empty()) throw ConfigError("model add: " + problem);
    psorr::OrientedPointSet set = psorr::LoadModelFile(args.file, args.spacing);
    // Checked before storing: a model that decomposes into nothing cannot be recognised.
    psorr::ModelLibrary probe;
    probe.Add(args.name, set.points, set.normals);
    const auto& graph = probe.models().front().graph;
    if (probe.pair_count() == 0) {
      throw Error(args.file + ": the model has " + std::to_string(graph.primitives.size()) +
                  " primitives and no two planes to hash; it cannot be recognised");
    }
    bool replaced = false;
    for (auto& [name, existing] : models) {
      if (name == args.name) existing = set, replaced = true;
    }
    if (!replaced) models.emplace_back(args.name, set);
    psorr::SaveLibrary(args.library, models);
    const PrimitiveCounts counts = CountPrimitives(graph);
    std::printf("%s model '%s' in %s: %zu points, %d planes, %d cylinders, %zu hashed pairs (%zu models)\n",
                replaced ? "replaced" : "added", args.name.c_str(), args.library.c_str(), set.points.size(), counts.planes,
                counts.cylinders, probe.pair_count(), models.size());
    return kExitOk;
  }
  if (!fs::exists(args.library)) throw IoError(args.library + ": no such model library");
  // The models already read build the table: the file is read once.
  psorr::ModelLibrary library;
  for (const auto& [name, set] : models) library.Add(name, set.points, set.normals);
  std::printf("%-24s %8s %7s %9s\n", "model", "points", "planes", "cylinders");
  for (std::size_t i = 0; i < models.size(); ++i) {
    const PrimitiveCounts counts = CountPrimitives(library.models()[i].graph);
    std::printf("%-24s %8zu %7d %9d\n", models[i].first.c_str(), models[i].second.points.size(), counts.planes,
                counts.cylinders);
  }
  std::printf("%zu models, %zu hashed pairs\n", models.size(), library.pair_count());
  return kExitOk;
}

}  // namespace percas::cli
