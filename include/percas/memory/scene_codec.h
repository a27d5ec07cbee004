#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "percas/cas/cas.h"
#include "percas/step_timing.h"

namespace percas {

class Registry;

// What a stored scene records besides the CAS itself.
struct SceneInfo {
  std::string id;                // scene id: 24 hex digits of a BSON ObjectId; empty: none stored
  std::string pipeline;          // pipeline name
  std::string pipeline_file;     // descriptor it was loaded from
  std::string percas_version;    // library version that stored it (set by EncodeScene)
  std::int64_t stored_at_ns = 0; // wall clock at encoding (set by EncodeScene when 0)
  std::vector<StepTiming> timings;
};

struct SceneCodecOptions {
  // Lossless PNG for colour and depth images: ~3× smaller, ~10 ms per VGA
  // frame to encode; off by default, since memory must not slow the loop.
  bool png_images = false;
  // Per-point normals and labels are derived views: a replay rebuilds them
  // by running their annotators, and hypotheses keep their point indices.
  // Stored only when asked for (each is 4–12 bytes a point).
  bool store_normals = false;
  bool store_labels = false;
};

// One scene as a BSON document (docs/memory.md gives the layout): frame
// metadata, every view, hypotheses and annotations. Features are written
// by the type system: small values as native BSON (queryable), numeric
// arrays, images and clouds as binary with dtype, shape and byte order.
// A cloud that is exactly its depth image back-projected (CloudFromDepth)
// and coloured by its colour image is stored as a reference to those
// views, not as 4.6 MB of copies per VGA frame; decoding rebuilds it bit
// for bit.
std::vector<std::uint8_t> EncodeScene(const Cas& cas, const SceneInfo& info,
                                      const SceneCodecOptions& options = {});

struct DecodedScene {
  Cas cas;
  SceneInfo info;
};

// Decodes a scene document. Types the registry knows at the stored version
// are decoded into their C++ types; any other annotation is kept as an
// OpaqueFeatureStructure. Throws TypeError naming the field at fault for a
// malformed, truncated or foreign document; never reads out of bounds.
DecodedScene DecodeScene(const std::uint8_t* data, std::size_t size, const Registry& registry);
inline DecodedScene DecodeScene(const std::vector<std::uint8_t>& bson, const Registry& registry) {
  return DecodeScene(bson.data(), bson.size(), registry);
}

// What a replay added to a stored scene (cas.origin() says where it was
// loaded from): scene annotations after origin.last_annotation_id,
// hypotheses after the first origin.hypotheses, and new annotations of the
// stored hypotheses. Stored beside the scene, whose document is never
// rewritten. `info.id` is the layer's own id (set when empty).
std::vector<std::uint8_t> EncodeSceneLayer(const Cas& cas, const SceneInfo& info);
// Adds a layer's annotations and hypotheses to a CAS decoded from its scene;
// throws TypeError naming the field at fault (or a hypothesis it lacks).
void ApplySceneLayer(Cas& cas, const std::uint8_t* data, std::size_t size, const Registry& registry);

// One feature structure's features as a BSON document, and back (the
// building blocks of the scene codec, also used for object documents).
std::vector<std::uint8_t> EncodeFeatures(FeatureStructure& value);
void DecodeFeatures(const std::uint8_t* data, std::size_t size, FeatureStructure& value);

// The document as MongoDB extended JSON (relaxed), for `percas memory show`.
std::string BsonToJson(const std::uint8_t* data, std::size_t size);

}  // namespace percas
