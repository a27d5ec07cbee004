#include "percas/error.h"
#include "percas/memory/perceptual_memory.h"
#include "sqlite_memory.h"

namespace percas {

std::unique_ptr<PerceptualMemory> OpenMemory(const std::string& uri) {
  if (uri.empty()) throw ConfigError("memory: empty URI (expected sqlite:PATH or a file path)");
  if (uri.rfind("sqlite:", 0) == 0) {
    const std::string path = uri.substr(7);
    if (path.empty()) throw ConfigError("memory '" + uri + "': no file after sqlite:");
    return std::make_unique<SqliteMemory>(path);
  }
  if (uri.rfind("mongodb://", 0) == 0 || uri.rfind("mongodb+srv://", 0) == 0) {
    throw ConfigError("memory '" + uri + "': the MongoDB store is not available in this version of percas "
                      "(use sqlite:PATH)");
  }
  const auto colon = uri.find("://");
  if (colon != std::string::npos) {
    throw ConfigError("memory '" + uri + "': unknown scheme '" + uri.substr(0, colon) +
                      "' (expected sqlite:PATH or a file path)");
  }
  return std::make_unique<SqliteMemory>(uri);
}

DecodedScene LoadScene(const PerceptualMemory& memory, const std::string& id, const Registry& registry) {
  const auto doc = memory.LoadSceneDocument(id);
  try {
    DecodedScene scene = DecodeScene(doc, registry);
    std::size_t n = 0;
    for (const auto& layer : memory.LoadSceneLayers(id)) {
      try {
        ApplySceneLayer(scene.cas, layer.data(), layer.size(), registry);
      } catch (const TypeError& e) {
        throw TypeError("layer " + std::to_string(n) + ": " + e.what());
      }
      ++n;
    }
    scene.cas.set_origin({memory.uri(), id, scene.cas.LastAnnotationRef().id, scene.cas.hypotheses().size()});
    return scene;
  } catch (const TypeError& e) {
    throw TypeError(memory.uri() + ": scene " + id + ": " + e.what());
  }
}

}  // namespace percas
