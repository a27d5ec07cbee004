#include "memory_browser.h"

#include <algorithm>
#include <cctype>
#include <functional>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "frame_json.h"
#include "utc_time.h"
#include "percas/error.h"
#include "percas/memory/object_query.h"
#include "percas/memory/scene_codec.h"
#include "percas/query/query.h"
#include "percas/render/overlay.h"
#include "percas/typesystem/object_identity.h"
#include "percas/typesystem/oriented_box.h"

namespace percas::cli {
namespace {

using json = nlohmann::ordered_json;

// A reply with this status and message, thrown inside a handler.
struct HttpError {
  int status;
  std::string message;
};

BrowserReply JsonReply(const json& doc, int status = 200) {
  return {status, "application/json", doc.dump(-1, ' ', false, json::error_handler_t::replace)};
}

// Runs a handler; what it throws becomes a JSON error, never an exception.
BrowserReply Guarded(const std::function<BrowserReply()>& handler) {
  try {
    return handler();
  } catch (const HttpError& e) {
    return JsonReply({{"error", e.message}}, e.status);
  } catch (const ConfigError& e) {
    return JsonReply({{"error", e.what()}}, 400);
  } catch (const std::exception& e) {
    return JsonReply({{"error", e.what()}}, 500);
  }
}

const std::string* Param(const MemoryBrowser::Params& params, const std::string& key) {
  const auto it = params.find(key);
  return it == params.end() ? nullptr : &it->second;
}

std::int64_t Integer(const MemoryBrowser::Params& params, const std::string& key, std::int64_t fallback,
                     std::int64_t min, std::int64_t max) {
  const std::string* text = Param(params, key);
  if (!text) return fallback;
  std::size_t used = 0;
  std::int64_t value = 0;
  try {
    value = std::stoll(*text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text->size()) throw HttpError{400, key + " '" + *text + "': expected an integer"};
  if (value < min || value > max) {
    throw HttpError{400, key + " " + *text + ": out of range [" + std::to_string(min) + ", " + std::to_string(max) + "]"};
  }
  return value;
}

bool Flag(const MemoryBrowser::Params& params, const std::string& key, bool fallback) {
  const std::string* text = Param(params, key);
  if (!text) return fallback;
  if (*text == "1" || *text == "true") return true;
  if (*text == "0" || *text == "false") return false;
  throw HttpError{400, key + " '" + *text + "': expected 0 or 1"};
}

void RequireSceneId(const std::string& id) {
  const bool hex = id.size() == 24 && std::all_of(id.begin(), id.end(), [](unsigned char c) { return std::isxdigit(c); });
  if (!hex) throw HttpError{400, "scene id '" + id + "': expected 24 hex digits"};
}

// The scene with its layers; an unknown id is a 404.
DecodedScene Load(const PerceptualMemory& memory, const std::string& id, const Registry& registry) {
  RequireSceneId(id);
  try {
    return LoadScene(memory, id, registry);
  } catch (const TypeError&) {
    throw;
  } catch (const Error& e) {
    const std::string message = e.what();
    const std::string missing = ": no scene " + id;
    if (message.size() >= missing.size() && message.compare(message.size() - missing.size(), missing.size(), missing) == 0) {
      throw HttpError{404, "no scene " + id};
    }
    throw;
  }
}

json SceneRow(const StoredScene& s) {
  return {{"id", s.id},           {"time_ns", s.time_ns},   {"time", UtcTime(s.time_ns)},
          {"frame_index", s.frame_index}, {"frame_id", s.frame_id}, {"source", s.source},
          {"pipeline", s.pipeline}, {"hypotheses", s.hypotheses}, {"bytes", s.bytes}};
}

std::string EncodePng(const cv::Mat& rgb) {
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  std::vector<unsigned char> png;
  // OpenCV's default settings: ~7 ms a VGA picture, faster than level 1
  // (whose filter strategy costs more than it saves).
  cv::imencode(".png", bgr, png);
  return std::string(png.begin(), png.end());
}

const Hypothesis* WithIdentity(const Cas& cas, const std::string& object_id) {
  for (const auto& h : cas.hypotheses()) {
    if (const auto* identity = h.Find<ObjectIdentity>(); identity && identity->object_id == object_id) return &h;
  }
  return nullptr;
}

}  // namespace

MemoryBrowser::MemoryBrowser(const PerceptualMemory& memory, const Registry& registry, std::optional<SemanticMap> map)
    : memory_(memory), registry_(registry), catalogue_(AttributeCatalogue::FromRegistry(registry)), map_(std::move(map)) {}

BrowserReply MemoryBrowser::Summary() const {
  return Guarded([&] {
    const MemoryStats stats = memory_.Stats();
    return JsonReply({{"uri", memory_.uri()},
                      {"scenes", stats.scenes},
                      {"objects", stats.objects},
                      {"scene_bytes", stats.scene_bytes},
                      {"first_ns", stats.first_ns},
                      {"last_ns", stats.last_ns},
                      {"map", map_.has_value()}});
  });
}

BrowserReply MemoryBrowser::Scenes(const Params& params) const {
  return Guarded([&] {
    constexpr std::int64_t kMin = std::numeric_limits<std::int64_t>::min(), kMax = std::numeric_limits<std::int64_t>::max();
    SceneQuery query;
    query.from_ns = Integer(params, "from", kMin, kMin, kMax);
    query.to_ns = Integer(params, "to", kMax, kMin, kMax);
    const auto limit = static_cast<std::size_t>(Integer(params, "limit", 100, 1, 10000));
    const std::string* order = Param(params, "order");
    if (order && *order != "asc" && *order != "desc") throw HttpError{400, "order '" + *order + "': expected asc or desc"};
    const bool newest_first = order && *order == "desc";
    std::vector<StoredScene> scenes;
    if (newest_first) {
      // The store lists by time ascending: the newest N are the tail.
      scenes = memory_.ListScenes(query);
      if (scenes.size() > limit) scenes.erase(scenes.begin(), scenes.end() - static_cast<std::ptrdiff_t>(limit));
      std::reverse(scenes.begin(), scenes.end());
    } else {
      query.limit = limit + 1;
      scenes = memory_.ListScenes(query);
    }
    const bool more = !newest_first && scenes.size() > limit;
    if (more) scenes.resize(limit);
    json rows = json::array();
    for (const auto& s : scenes) rows.push_back(SceneRow(s));
    return JsonReply({{"scenes", std::move(rows)}, {"more", more}});
  });
}

BrowserReply MemoryBrowser::Scene(const std::string& id) const {
  return Guarded([&] {
    const DecodedScene scene = Load(memory_, id, registry_);
    FrameResult result;
    for (const auto& t : scene.info.timings) result.total_ms += t.ms;
    result.timings = scene.info.timings;
    json doc;
    doc["id"] = id;
    doc["time"] = UtcTime(scene.cas.stamp_ns());
    doc["pipeline"] = scene.info.pipeline;
    doc["pipeline_file"] = scene.info.pipeline_file;
    doc["percas_version"] = scene.info.percas_version;
    doc["stored_at"] = UtcTime(scene.info.stored_at_ns);
    doc["frame"] = json::parse(FrameToJsonLine(scene.cas, result));
    return JsonReply(doc);
  });
}

BrowserReply MemoryBrowser::SceneImage(const std::string& id, const Params& params) const {
  return Guarded([&] {
    const bool overlay = Flag(params, "overlay", true);
    const bool labels = Flag(params, "labels", true);
    const auto width = static_cast<int>(Integer(params, "width", 0, 0, 4096));
    const std::string* crop = Param(params, "crop");
    const DecodedScene scene = Load(memory_, id, registry_);
    // A crop needs its object's box, drawn or not.
    OverlayScene drawing = overlay || crop ? OverlaySceneOf(scene.cas) : OverlayBackgroundOf(scene.cas);
    if (drawing.background.empty()) throw HttpError{404, "scene " + id + " has no picture (no colour view and no cloud)"};
    Roi region{0, 0, drawing.background.width(), drawing.background.height()};
    if (crop) {
      // One hypothesis (by id or identity), drawn alone, with a margin.
      const auto& hs = scene.cas.hypotheses();
      std::size_t k = 0;
      while (k < hs.size() && hs[k].id() != *crop) ++k;
      if (k == hs.size()) {
        const Hypothesis* h = WithIdentity(scene.cas, *crop);
        if (h) k = static_cast<std::size_t>(h - &hs[0]);
      }
      if (k >= hs.size() || k >= drawing.objects.size()) throw HttpError{404, "scene " + id + " has no hypothesis " + *crop};
      const Roi box = drawing.objects[k].box;
      drawing.objects = {drawing.objects[k]};
      if (box.empty()) throw HttpError{404, "hypothesis " + *crop + " of scene " + id + " is not in the picture"};
      const int margin = std::max(8, std::max(box.width, box.height) / 5);
      const int x0 = std::max(0, box.x - margin), y0 = std::max(0, box.y - margin);
      const int x1 = std::min(drawing.background.width(), box.x + box.width + margin);
      const int y1 = std::min(drawing.background.height(), box.y + box.height + margin);
      region = Roi{x0, y0, x1 - x0, y1 - y0};
    }
    OverlayOptions options;
    options.labels = labels;
    if (crop) options.labels = options.support_outlines = false;
    Image picture = overlay ? DrawOverlay(drawing, options) : drawing.background;
    cv::Mat full(picture.height(), picture.width(), CV_8UC3, picture.data());
    cv::Mat part = full(cv::Rect(region.x, region.y, region.width, region.height));
    if (width > 0 && width < part.cols) {
      cv::Mat small;
      cv::resize(part, small, cv::Size(width, std::max(1, part.rows * width / part.cols)), 0, 0, cv::INTER_AREA);
      part = small;
    }
    return BrowserReply{200, "image/png", EncodePng(part)};
  });
}

BrowserReply MemoryBrowser::Objects(const Params& params) const {
  return Guarded([&] {
    ObjectQuery query;
    const std::string* state = Param(params, "state");
    if (state) {
      const auto& names = ObjectStateNames();
      if (*state == "any") {
        query.states.clear();
      } else if (std::find(names.begin(), names.end(), *state) != names.end()) {
        query.states = {*state};
      } else {
        throw HttpError{400, "state '" + *state + "': expected present, occluded, gone or any"};
      }
    }
    // A page of the ranked answer: a memory of 10^4 objects is 12 MB of JSON.
    const auto limit = static_cast<std::size_t>(Integer(params, "limit", 200, 1, 10000));
    const auto offset = static_cast<std::size_t>(Integer(params, "offset", 0, 0, std::numeric_limits<std::int32_t>::max()));
    // One more than the page tells whether there is a next one.
    query.offset = offset;
    query.limit = limit + 1;
    ObjectQueryResult result = memory_.FindObjects(query);
    const bool more = result.objects.size() > limit;
    if (more) result.objects.resize(limit);
    json doc = json::parse(AnswerJson(result, catalogue_, SystemClockNs()));
    doc["offset"] = offset;
    doc["more"] = more;
    return JsonReply(doc);
  });
}

BrowserReply MemoryBrowser::Object(const std::string& id, const Params& params) const {
  return Guarded([&] {
    if (id.empty() || id.size() > 256) throw HttpError{400, "object id: expected 1 to 256 characters"};
    const auto limit = static_cast<std::size_t>(Integer(params, "limit", 20, 1, 500));
    const std::optional<StoredObject> object = memory_.FindObject(id);
    if (!object) throw HttpError{404, "no object " + id};
    ObjectQuery all;
    all.states.clear();
    const json answer = json::parse(AnswerJson(MatchObjects(std::vector<StoredObject>{*object}, all), catalogue_, SystemClockNs()));
    json doc;
    doc["object"] = answer["objects"].at(0);
    // Sightings: the scenes of its time span that hold its identity, newest
    // first; each scene is decoded, so at most `limit` are looked at.
    SceneQuery span;
    span.from_ns = object->first_seen_ns;
    span.to_ns = object->last_seen_ns;
    std::vector<StoredScene> scenes = memory_.ListScenes(span);
    std::reverse(scenes.begin(), scenes.end());
    json sightings = json::array();
    std::size_t looked = 0;
    for (const auto& s : scenes) {
      if (looked == limit) break;
      ++looked;
      const DecodedScene scene = LoadScene(memory_, s.id, registry_);
      const Hypothesis* h = WithIdentity(scene.cas, id);
      if (!h) continue;
      json sighting{{"scene", s.id}, {"time_ns", s.time_ns}, {"time", UtcTime(s.time_ns)}, {"frame_id", s.frame_id},
                    {"hypothesis", h->id()}};
      if (const auto* box = h->Find<OrientedBox>()) {
        Eigen::Vector3d p = box->position.cast<double>();
        sighting["sensor_position"] = {p.x(), p.y(), p.z()};
        if (scene.cas.camera_to_world()) {
          const Eigen::Vector3d w = *scene.cas.camera_to_world() * p;
          sighting["world_position"] = {w.x(), w.y(), w.z()};
        }
      }
      sightings.push_back(std::move(sighting));
    }
    doc["sightings"] = std::move(sightings);
    doc["scenes_in_span"] = scenes.size();
    doc["scenes_looked_at"] = looked;
    return JsonReply(doc);
  });
}

BrowserReply MemoryBrowser::Query(const std::string& body) const {
  return Guarded([&] {
    const json request = json::parse(body, nullptr, false);
    if (request.is_discarded() || !request.is_object()) throw HttpError{400, "the body is not a JSON object"};
    if (!request.contains("detect")) {
      throw HttpError{400, "only detect queries are answered here (the browser never writes the memory; examine with percas query)"};
    }
    percas::Query query = ParseJsonQuery(body);
    query.Validated(catalogue_);
    const ObjectQueryResult result = AnswerQuery(query, memory_, map_ ? &*map_ : nullptr);
    return BrowserReply{200, "application/json", AnswerJson(result, catalogue_, SystemClockNs())};
  });
}

}  // namespace percas::cli
