// Builds a frame in memory, runs a pipeline on it and reads the results:
// what an executive does when frames come from its own driver, not files.
#include <filesystem>
#include <iostream>

#include <percas/engine.h>
#include <percas/error.h>
#include <percas/memory/perceptual_memory.h>
#include <percas/pipeline/pipeline_loader.h>
#include <percas/query/query.h>
#include <percas/registry.h>
#include <percas/types/feature_json.h>
#include <percas/typesystem.h>

#include "depth_stats.h"  // the example plugin's type (docs/examples/plugin)

int main() {
  try {
    percas::Registry registry;
    registry.LoadDefaultPlugins();  // PERCAS_PLUGIN_PATH, then the installed plugins

    // Frames built in memory need no source: section.
    const auto config = percas::ParsePipeline(R"(
steps:
  - annotator: PointCounter
    params: {min_depth: 0.5, max_depth: 2.0}
  - annotator: DepthStatistics
  - annotator: NormalEstimator
  - annotator: PlaneAnnotator
    params: {min_inliers: 500}
)", "<consumer>", registry);
    percas::Engine engine(config, registry);

    // A 40 × 30 organized cloud: a wall 1.25 m away.
    percas::Cas cas;
    percas::PointCloud cloud(40, 30);
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      cloud.positions()[i] = Eigen::Vector3f(0.01f * static_cast<float>(i % 40) - 0.2f,
                                             0.01f * static_cast<float>(i / 40) - 0.15f, 1.25f);
    }
    cas.cloud() = std::move(cloud);

    const percas::FrameResult result = engine.Process(cas);
    for (const auto& failure : result.failures) std::cerr << failure.message << "\n";
    for (const auto& a : cas.scene_annotations()) {
      std::cout << a.annotator << ": " << a.value->type_name() << " " << percas::FeaturesToJson(*a.value) << "\n";
    }
    // Typed access: the built-in types through the installed umbrella
    // header, a plugin's type through the plugin's own header.
    const auto stats = cas.Select<depth_statistics::DepthStats>();
    const auto planes = cas.Select<percas::Plane>();
    if (stats.size() != 1 || planes.empty()) {
      std::cerr << "consumer: expected one DepthStats and a plane\n";
      return 1;
    }
    std::cout << "median_depth=" << stats[0]->median_depth << "\n";
    std::cout << "plane_distance=" << planes[0]->coefficients[3] << " role=" << percas::EnumName(planes[0]->role)
              << " inliers=" << planes[0]->inlier_count << "\n";
    // A type whose header this executive lacks is still readable by name.
    const auto* count = registry.FindType("example.PointCount");
    std::cout << (count ? "PointCount registered by " + count->origin : "no PointCount type") << "\n";

    // Asking a perceptual memory for what it remembers (docs/queries.md):
    // one remembered red cylinder, then a detect query built in C++ and
    // checked against what the loaded annotators declare.
    const std::string path = (std::filesystem::temp_directory_path() / "percas_consumer_memory.db").string();
    std::filesystem::remove(path);
    auto memory = percas::OpenMemory("sqlite:" + path);
    percas::StoredObject mug;
    mug.id = "mug-1";
    mug.state = "present";
    mug.pose.frame = "world";
    mug.pose.position = Eigen::Vector3d(0.4, 0.1, 0.8);
    for (const auto& [key, value] : {std::pair{"color", "red"}, std::pair{"shape", "cylinder"}}) {
      percas::ObjectAttribute a;
      a.key = key;
      a.value = value;
      mug.attributes.push_back(a);
    }
    memory->PutObject(mug);
    const auto catalogue = percas::AttributeCatalogue::FromRegistry(registry);
    const auto query = percas::Query::Detect().Where("color", "red").Where("shape", "cylinder");
    const percas::ObjectQueryResult found = memory->FindObjects(query.Validated(catalogue).detect());
    std::cout << "detect red cylinder: " << found.objects.size() << " object(s)"
              << (found.objects.empty() ? "" : ", first " + found.objects[0].id) << "\n";
    std::filesystem::remove(path);
    if (found.objects.size() != 1) return 1;
    return result.failures.empty() ? 0 : 1;
  } catch (const percas::Error& e) {
    std::cerr << "consumer: " << e.what() << "\n";
    return 1;
  }
}
