#include <algorithm>
#include <cmath>
#include <map>
#include <optional>

#include "bson_features.h"
#include "memory_uri.h"
#if PERCAS_WITH_MONGODB
#include "mongo_module.h"
#endif
#include "percas/annotator/services.h"
#include "percas/error.h"
#include "percas/io/file_limits.h"
#include "percas/memory/perceptual_memory.h"
#include "percas/registry.h"
#include "percas/typesystem/object_belief.h"
#include "sqlite_memory.h"

namespace percas {

std::string RedactUri(const std::string& text) {
  // Every "scheme://user:password@" in the text (a URI, or a driver message
  // quoting one) keeps its user and loses its password.
  std::string out = text;
  for (std::size_t scheme = out.find("://"); scheme != std::string::npos; scheme = out.find("://", scheme + 3)) {
    const std::size_t start = scheme + 3;
    const std::size_t end = out.find_first_of("/?# \t\n'\"", start);
    const std::size_t at = out.rfind('@', end == std::string::npos ? out.size() : end);
    if (at == std::string::npos || at < start) continue;
    const std::size_t colon = out.find(':', start);
    if (colon == std::string::npos || colon > at) continue;
    out.replace(colon + 1, at - colon - 1, "***");
  }
  return out;
}

std::unique_ptr<PerceptualMemory> OpenMemory(const std::string& uri, MemoryAccess access) {
  const bool read_only = access == MemoryAccess::kReadOnly;
  if (uri.empty()) throw ConfigError("memory: empty URI (expected sqlite:PATH or a file path)");
  if (uri.rfind("sqlite:", 0) == 0) {
    const std::string path = uri.substr(7);
    if (path.empty()) throw ConfigError("memory '" + uri + "': no file after sqlite:");
    return std::make_unique<SqliteMemory>(path, read_only);
  }
  if (IsMongoUri(uri)) {
#if PERCAS_WITH_MONGODB
    return OpenMongoMemory(uri, read_only);
#else
    (void)read_only;
    throw ConfigError("memory '" + RedactUri(uri) +
                      "': this percas was built without MongoDB (PERCAS_WITH_MONGODB=OFF); rebuild with "
                      "-DPERCAS_WITH_MONGODB=ON or use sqlite:PATH");
#endif
  }
  if (const std::string scheme = UnknownMemoryScheme(uri); !scheme.empty()) {
    throw ConfigError("memory '" + RedactUri(uri) + "': unknown scheme '" + scheme +
                      "' (expected sqlite:PATH or a file path)");
  }
  return std::make_unique<SqliteMemory>(uri, read_only);
}

namespace {

// The fields stores index a scene by, from its CAS and info.
EncodedDocument DescribeScene(const Cas& cas, const SceneInfo& info) {
  EncodedDocument d;
  d.kind = EncodedDocument::Kind::kScene;
  d.id = info.id;
  d.stored_at_ns = info.stored_at_ns;
  d.time_ns = cas.stamp_ns() ? cas.stamp_ns() : info.stored_at_ns;
  d.frame_index = cas.frame_index();
  d.frame_id = cas.frame_id();
  d.source = cas.source();
  d.pipeline = info.pipeline;
  d.hypotheses = static_cast<std::int64_t>(cas.hypotheses().size());
  std::map<std::string, std::int64_t> types;
  for (const auto& a : cas.scene_annotations()) ++types[std::string(a.value->type_name())];
  for (const auto& h : cas.hypotheses()) {
    for (const auto& a : h.annotations()) ++types[std::string(a.value->type_name())];
  }
  d.types.assign(types.begin(), types.end());
  return d;
}

std::string ObjectIdField(const bson_iter_t& root, const char* key, const char* what) {
  const bson_iter_t field = bson_detail::RequireField(root, key, "");
  if (!BSON_ITER_HOLDS_OID(&field)) throw TypeError(std::string(key) + ": " + what + " is an ObjectId");
  return bson_detail::ObjectIdHex(*bson_iter_oid(&field));
}

}  // namespace

EncodedDocument EncodeSceneDocument(const Cas& cas, SceneInfo info, const SceneCodecOptions& options) {
  if (info.id.empty()) info.id = bson_detail::NewObjectIdHex();
  if (info.stored_at_ns == 0) info.stored_at_ns = SystemClockNs();
  EncodedDocument d = DescribeScene(cas, info);
  d.bson = EncodeScene(cas, info, options);
  return d;
}

EncodedDocument EncodeLayerDocument(const Cas& cas, SceneInfo info) {
  if (!cas.origin()) throw Error("this CAS was not loaded from a memory: store it as a scene");
  if (info.id.empty()) info.id = bson_detail::NewObjectIdHex();
  if (info.stored_at_ns == 0) info.stored_at_ns = SystemClockNs();
  EncodedDocument d;
  d.kind = EncodedDocument::Kind::kLayer;
  d.bson = EncodeSceneLayer(cas, info);
  d.id = info.id;
  d.scene_id = cas.origin()->scene_id;
  d.stored_at_ns = info.stored_at_ns;
  d.pipeline = info.pipeline;
  return d;
}

namespace {

// An object's attributes as the "attributes" array of its document.
struct AttributeList {
  std::vector<ObjectAttribute> attributes;
  void Serialize(FeatureVisitor& v) { v("attributes", attributes, "what queries match, with provenance"); }
};

// A pose as objects stored it before poses had extents.
struct LegacyPose {
  std::string frame;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector4d orientation = Eigen::Vector4d(0, 0, 0, 1);
  void Serialize(FeatureVisitor& v) {
    v("frame", frame, "world or sensor");
    v("position", position, "box centre, metres");
    v("orientation", orientation, "qx, qy, qz, qw");
  }
};

}  // namespace

std::vector<std::uint8_t> EncodeObjectDocument(const StoredObject& object) {
  bson_detail::OwnedBson doc;
  bson_append_utf8(doc.get(), "identity", -1, object.id.data(), static_cast<int>(object.id.size()));
  bson_append_utf8(doc.get(), "state", -1, object.state.data(), static_cast<int>(object.state.size()));
  bson_append_date_time(doc.get(), "first_seen", -1, object.first_seen_ns / 1000000);
  bson_append_date_time(doc.get(), "last_seen", -1, object.last_seen_ns / 1000000);
  bson_append_int64(doc.get(), "first_seen_ns", -1, object.first_seen_ns);
  bson_append_int64(doc.get(), "last_seen_ns", -1, object.last_seen_ns);
  if (!object.pose.frame.empty()) {
    ObjectPose pose = object.pose;  // a copy: the visitor takes it mutably
    bson_detail::AppendStruct(doc.get(), "pose", pose);
  }
  if (!object.attributes.empty()) {
    AttributeList list{object.attributes};
    bson_detail::WriteStruct(doc.get(), list);
  }
  if (!object.aliases.empty()) {
    bson_t list;
    bson_append_array_begin(doc.get(), "aliases", -1, &list);
    for (std::size_t k = 0; k < object.aliases.size(); ++k) {
      const std::string& alias = object.aliases[k];
      bson_append_utf8(&list, std::to_string(k).c_str(), -1, alias.data(), static_cast<int>(alias.size()));
    }
    bson_append_array_end(doc.get(), &list);
  }
  if (!object.document.empty()) {
    bson_t belief;
    bson_detail::InitStaticChecked(&belief, object.document.data(), object.document.size(), "object " + object.id);
    bson_append_document(doc.get(), "belief", -1, &belief);
  }
  return doc.Bytes();
}

StoredObject DecodeObjectDocument(const std::uint8_t* data, std::size_t size) {
  using namespace bson_detail;
  bson_t doc;
  InitStaticChecked(&doc, data, size, "object document");
  bson_iter_t root, it;
  bson_iter_init(&root, &doc);
  StoredObject o;
  o.id = ReadString(RequireField(root, "identity", ""), "identity");
  o.state = ReadString(RequireField(root, "state", ""), "state");
  o.first_seen_ns = ReadInteger(RequireField(root, "first_seen_ns", ""), "first_seen_ns");
  o.last_seen_ns = ReadInteger(RequireField(root, "last_seen_ns", ""), "last_seen_ns");
  if (FindField(root, "belief", &it)) {
    if (!BSON_ITER_HOLDS_DOCUMENT(&it)) throw TypeError("belief: expected a document");
    std::uint32_t length = 0;
    const std::uint8_t* body = nullptr;
    bson_iter_document(&it, &length, &body);
    o.document.assign(body, body + length);
  }
  if (FindField(root, "pose", &it)) {
    const bson_iter_t pose = Recurse(it, false, "pose");
    bson_iter_t extent;
    if (FindField(pose, "extent", &extent)) {
      ReadStruct(pose, o.pose, "pose");
    } else {
      LegacyPose legacy;  // stored before poses had extents
      ReadStruct(pose, legacy, "pose");
      o.pose.frame = std::move(legacy.frame);
      o.pose.position = legacy.position;
      o.pose.orientation = legacy.orientation;
    }
  }
  if (FindField(root, "attributes", &it)) {
    AttributeList list;
    ReadStruct(root, list, "", OtherFields::kAllowed);
    o.attributes = std::move(list.attributes);
  }
  if (FindField(root, "aliases", &it)) {
    bson_iter_t list = Recurse(it, true, "aliases");
    for (std::size_t k = 0; bson_iter_next(&list); ++k) {
      o.aliases.push_back(ReadString(list, "aliases[" + std::to_string(k) + "]"));
    }
  }
  return o;
}

namespace {

// A document of a collection, checked and described for its store.
struct PreparedDocument {
  std::optional<EncodedDocument> encoded;  // a scene or layer
  std::optional<StoredObject> object;
};

PreparedDocument PrepareDocument(const std::string& collection, const std::uint8_t* data, std::size_t size) {
  PreparedDocument out;
  if (size > kMaxDocumentBytes) {
    throw TypeError("a document of " + ByteSize(size) + " is more than the " + ByteSize(kMaxDocumentBytes) +
                    " limit for one document");
  }
  if (collection == "scenes") {
    // Decoding checks the document and gives what stores index it by; the
    // document itself is stored as it came. Unknown types need no plugin.
    const Registry registry;
    const DecodedScene scene = DecodeScene(data, size, registry);
    if (scene.info.id.empty()) throw TypeError("scene document without _id");
    // What the codec takes as values, a robot cannot use: refused on import.
    if (const auto& k = scene.cas.intrinsics()) {
      const bool usable = k->width > 0 && k->height > 0 && std::isfinite(k->fx) && k->fx > 0 && std::isfinite(k->fy) &&
                          k->fy > 0 && std::isfinite(k->cx) && std::isfinite(k->cy) && std::isfinite(k->depth_scale) &&
                          k->depth_scale > 0;
      if (!usable) throw TypeError("intrinsics: need positive sizes, positive finite fx, fy and depth_scale, finite cx, cy");
    }
    if (const auto& pose = scene.cas.camera_to_world(); pose && !pose->matrix().allFinite()) {
      throw TypeError("camera pose: not finite");
    }
    out.encoded = DescribeScene(scene.cas, scene.info);
    out.encoded->bson.assign(data, data + size);
    return out;
  }
  if (collection == "scene_layers") {
    bson_t doc;
    bson_detail::InitStaticChecked(&doc, data, size, "scene layer");
    bson_iter_t root;
    bson_iter_init(&root, &doc);
    EncodedDocument d;
    d.kind = EncodedDocument::Kind::kLayer;
    d.id = ObjectIdField(root, "_id", "a layer id");
    d.scene_id = ObjectIdField(root, "scene_id", "a scene id");
    d.stored_at_ns = bson_detail::ReadInteger(bson_detail::RequireField(root, "stored_at_ns", ""), "stored_at_ns");
    d.bson.assign(data, data + size);
    out.encoded = std::move(d);
    return out;
  }
  if (collection == "objects") {
    StoredObject object = DecodeObjectDocument(data, size);
    const auto& states = PercasEnumNames(ObjectState{});
    if (std::find(states.begin(), states.end(), object.state) == states.end()) {
      throw TypeError("state: '" + object.state + "' is not an object state (present, occluded, gone)");
    }
    out.object = std::move(object);
    return out;
  }
  throw ConfigError("collection '" + collection + "': expected scenes, scene_layers or objects");
}

}  // namespace

void PerceptualMemory::InsertDocument(const std::string& collection, const std::uint8_t* data, std::size_t size) {
  const PreparedDocument prepared = PrepareDocument(collection, data, size);
  if (prepared.encoded) StoreEncoded(*prepared.encoded);
  if (prepared.object) PutObject(*prepared.object);
}

void PerceptualMemory::CheckDocument(const std::string& collection, const std::uint8_t* data, std::size_t size) {
  (void)PrepareDocument(collection, data, size);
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
