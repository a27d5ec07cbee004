#pragma once

#include <map>
#include <memory>
#include <optional>
#include <string>

#include "percas/memory/perceptual_memory.h"
#include "percas/query/attribute_catalogue.h"
#include "percas/registry.h"
#include "percas/world/semantic_map.h"

namespace percas::cli {

// One answer of the browser's API: JSON (errors as {"error": ...}) or a PNG.
struct BrowserReply {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
};

// What `percas serve` answers, without the HTTP around it: every method
// reads the memory and never writes it, and turns bad input into a 4xx
// reply instead of an exception.
class MemoryBrowser {
 public:
  using Params = std::multimap<std::string, std::string>;

  MemoryBrowser(const PerceptualMemory& memory, const Registry& registry, std::optional<SemanticMap> map = std::nullopt);

  // GET /api/scenes?from=NS&to=NS&limit=N&order=asc|desc
  BrowserReply Scenes(const Params& params) const;
  // GET /api/scenes/{id}: the scene as a line of percas run, and its timings.
  BrowserReply Scene(const std::string& id) const;
  // GET /api/scenes/{id}/image.png?overlay=0|1&labels=0|1&width=W&crop=HYPOTHESIS
  BrowserReply SceneImage(const std::string& id, const Params& params) const;
  // GET /api/objects?state=present|occluded|gone|any&limit=N&offset=K: a page
  // of the remembered objects (most recently seen first) and their total.
  BrowserReply Objects(const Params& params) const;
  // GET /api/objects/{id}?limit=N: the belief and its sightings, newest first.
  BrowserReply Object(const std::string& id, const Params& params) const;
  // POST /api/query: a detect query as percas query takes it.
  BrowserReply Query(const std::string& body) const;
  // GET /api/memory: the memory's URI and counts.
  BrowserReply Summary() const;

 private:
  const PerceptualMemory& memory_;
  const Registry& registry_;
  AttributeCatalogue catalogue_;
  std::optional<SemanticMap> map_;
};

// The page and its script, built into the binary (tools/percas/web/).
struct WebAsset {
  const char* path;  // "/", "/app.js", "/style.css"
  const char* content_type;
  const unsigned char* data;
  std::size_t size;
};
const std::vector<WebAsset>& WebAssets();

}  // namespace percas::cli
