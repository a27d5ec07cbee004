// Builds a frame in memory, runs a pipeline on it and reads the results:
// what an executive does when frames come from its own driver, not files.
#include <iostream>

#include <percas/engine.h>
#include <percas/error.h>
#include <percas/pipeline/pipeline_loader.h>
#include <percas/registry.h>
#include <percas/types/feature_json.h>

int main() {
  try {
    percas::Registry registry;
    registry.LoadDefaultPlugins();  // PERCAS_PLUGIN_PATH, then the installed plugins

    const auto config = percas::ParsePipeline(R"(
source: {type: pcd}
steps:
  - annotator: PointCounter
    params: {min_depth: 0.5, max_depth: 2.0}
  - annotator: DepthStatistics
)", "<consumer>", registry);
    percas::Engine engine(config, registry);

    // A 40 × 30 organized cloud: a wall 1.25 m away.
    percas::Cas cas;
    percas::PointCloud cloud(40, 30);
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      cloud.positions()[i] = Eigen::Vector3f(0.01f * static_cast<float>(i % 40), 0.f, 1.25f);
    }
    cas.cloud() = std::move(cloud);

    const percas::FrameResult result = engine.Process(cas);
    for (const auto& failure : result.failures) std::cerr << failure.message << "\n";
    for (const auto& a : cas.scene_annotations()) {
      std::cout << a.annotator << ": " << a.value->type_name() << " "
                << percas::FeaturesToJson(*a.value) << "\n";
    }
    // Typed access without the plugin's headers goes through the visitor;
    // with them, cas.Select<T>() gives the structs.
    const auto* count = registry.FindType("example.PointCount");
    std::cout << (count ? "PointCount registered by " + count->origin : "no PointCount type") << "\n";
    std::string json = percas::FeaturesToJson(*cas.scene_annotations().at(0).value);
    const auto in_range = json.substr(json.find("\"in_range\":") + 11);
    std::cout << "in_range=" << in_range.substr(0, in_range.find(',')) << " of "
              << cas.cloud()->size() << "\n";
    json = percas::FeaturesToJson(*cas.scene_annotations().at(1).value);
    const auto median = json.substr(json.find("\"median_depth\":") + 15);
    std::cout << "median_depth=" << median.substr(0, median.find_first_of(",}")) << "\n";
    return result.failures.empty() ? 0 : 1;
  } catch (const percas::Error& e) {
    std::cerr << "consumer: " << e.what() << "\n";
    return 1;
  }
}
