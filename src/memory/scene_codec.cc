#include "percas/memory/scene_codec.h"

#include <chrono>
#include <cstring>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "bson_features.h"
#include "percas/cas/depth_cloud.h"
#include "percas/annotator/services.h"
#include "io/png_header.h"
#include "percas/error.h"
#include "percas/memory/opaque_feature_structure.h"
#include "percas/registry.h"
#include "percas/version.h"

namespace percas {

using namespace bson_detail;

namespace {

constexpr const char* kSceneFormat = "percas.scene";
// Version 2 added clouds stored as references to their depth and colour
// images (positions_from, colors_from); version 1 documents still decode.
constexpr int kSceneFormatVersion = 2;
constexpr int kOldestSceneFormatVersion = 1;

// The scene's "frame" document (its datetime "stamp" is derived, beside it).
struct FrameRecord {
  std::int64_t index = 0;
  std::string id;
  std::string source;
  std::int64_t stamp_ns = 0;

  static FrameRecord Of(const Cas& cas) {
    return {static_cast<std::int64_t>(cas.frame_index()), cas.frame_id(), cas.source(), cas.stamp_ns()};
  }
  void ApplyTo(Cas& cas) const {
    if (index < 0) throw TypeError("frame.index: negative");
    cas.set_frame_index(static_cast<std::uint64_t>(index));
    cas.set_frame_id(id);
    cas.set_source(source);
    cas.set_stamp_ns(stamp_ns);
  }
  void Serialize(FeatureVisitor& v) {
    v("index", index, "frame number in its run, from 0");
    v("id", id, "the frame's name (file stem)");
    v("source", source, "file path or URI it was read from");
    v("stamp_ns", stamp_ns, "capture time, ns since the epoch (0: unknown)");
  }
};

// views.camera_to_world: the 3×4 [R | t], row by row (exact, unlike a
// quaternion). Stored as the 4×3 transpose so that its column-major
// elements are the rows.
struct PoseRecord {
  Eigen::Matrix<double, 4, 3> transposed = Eigen::Matrix<double, 4, 3>::Zero();

  static PoseRecord Of(const Eigen::Isometry3d& pose) {
    PoseRecord r;
    r.transposed = pose.matrix().topRows<3>().transpose();
    return r;
  }
  Eigen::Isometry3d Pose() const {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.matrix().topRows<3>() = transposed.transpose();
    return pose;
  }
  void Serialize(FeatureVisitor& v) { v("camera_to_world", transposed, "[R | t], 12 numbers row by row"); }
};

std::string Key(std::size_t i) { return std::to_string(i); }

// ------------------------------------------------------------ encoding

void AppendImage(bson_t* views, const char* key, const Image& image, bool png) {
  bson_t doc;
  bson_append_document_begin(views, key, -1, &doc);
  bson_append_int32(&doc, "width", -1, image.width());
  bson_append_int32(&doc, "height", -1, image.height());
  const std::string_view format = PixelFormatName(image.format());
  bson_append_utf8(&doc, "format", -1, format.data(), static_cast<int>(format.size()));
  const ScalarType dtype = image.format() == PixelFormat::kRgb8     ? ScalarType::kUInt8
                           : image.format() == PixelFormat::kMono16 ? ScalarType::kUInt16
                                                                    : ScalarType::kFloat32;
  const int channels = image.format() == PixelFormat::kRgb8 ? 3 : 1;
  const std::vector<std::int64_t> shape{image.height(), image.width(), channels};
  if (png && image.format() != PixelFormat::kMonoF32 && !image.empty()) {
    const int type = image.format() == PixelFormat::kRgb8 ? CV_8UC3 : CV_16UC1;
    cv::Mat mat(image.height(), image.width(), type, const_cast<std::uint8_t*>(image.data()));
    if (image.format() == PixelFormat::kRgb8) {
      cv::Mat bgr;
      cv::cvtColor(mat, bgr, cv::COLOR_RGB2BGR);
      mat = bgr;
    }
    std::vector<std::uint8_t> encoded;
    if (!cv::imencode(".png", mat, encoded, {cv::IMWRITE_PNG_COMPRESSION, 1})) {
      throw IoError(std::string("views.") + key + ": PNG encoding failed");
    }
    AppendBlob(&doc, "pixels", dtype, shape, encoded.data(), encoded.size(), "png");
  } else {
    AppendBlob(&doc, "pixels", dtype, shape, image.data(), image.byte_size());
  }
  bson_append_document_end(views, &doc);
}

// Which parts of the cloud are stored as references to other views.
struct CloudReferences {
  bool positions_from_depth = false;
  bool colors_from_color = false;
};

CloudReferences FindCloudReferences(const Cas& cas) {
  CloudReferences r;
  const PointCloud& cloud = *cas.cloud();
  r.positions_from_depth =
      cas.depth() && cas.intrinsics() && PositionsMatchDepth(cloud.positions(), *cas.depth(), *cas.intrinsics());
  r.colors_from_color = cloud.has_colors() && cas.color() && ColorsMatchImage(cloud.colors(), *cas.color());
  return r;
}

void AppendCloud(bson_t* views, const PointCloud& cloud, const CloudReferences& references,
                 const SceneCodecOptions& options) {
  bson_t doc;
  bson_append_document_begin(views, "cloud", -1, &doc);
  bson_append_int32(&doc, "width", -1, cloud.width());
  bson_append_int32(&doc, "height", -1, cloud.height());
  const auto n = static_cast<std::int64_t>(cloud.size());
  const auto check = [&](std::size_t entries, const std::string& what) {
    if (entries != cloud.size()) {
      throw TypeError("views.cloud." + what + ": " + std::to_string(entries) + " entries for " +
                      std::to_string(cloud.size()) + " points");
    }
  };
  if (cloud.has_colors()) check(cloud.colors().size(), "colors");
  if (cloud.has_normals()) check(cloud.normals().size(), "normals");
  if (cloud.has_labels()) check(cloud.labels().size(), "labels");
  for (const auto& [name, values] : cloud.attributes()) check(values.size(), "attributes." + name);
  const auto bytes = [](const auto& v) { return reinterpret_cast<const std::uint8_t*>(v.data()); };
  if (references.positions_from_depth) {
    bson_append_utf8(&doc, "positions_from", -1, "depth", -1);
  } else {
    AppendBlob(&doc, "positions", ScalarType::kFloat32, {n, 3}, bytes(cloud.positions()),
               cloud.positions().size() * sizeof(Eigen::Vector3f));
  }
  if (references.colors_from_color) {
    bson_append_utf8(&doc, "colors_from", -1, "color", -1);
  } else if (cloud.has_colors()) {
    AppendBlob(&doc, "colors", ScalarType::kUInt8, {n, 3}, bytes(cloud.colors()), cloud.colors().size() * 3);
  }
  if (cloud.has_normals() && options.store_normals) {
    AppendBlob(&doc, "normals", ScalarType::kFloat32, {n, 3}, bytes(cloud.normals()),
               cloud.normals().size() * sizeof(Eigen::Vector3f));
  }
  if (cloud.has_labels() && options.store_labels) {
    AppendBlob(&doc, "labels", ScalarType::kUInt32, {n}, bytes(cloud.labels()), cloud.labels().size() * 4);
  }
  bson_t attributes;
  bson_append_document_begin(&doc, "attributes", -1, &attributes);
  for (const auto& [name, values] : cloud.attributes()) {
    AppendBlob(&attributes, name, ScalarType::kFloat32, {n}, bytes(values), values.size() * sizeof(float));
  }
  bson_append_document_end(&doc, &attributes);
  bson_append_document_end(views, &doc);
}

void AppendAnnotations(bson_t* parent, const std::vector<Annotation>& annotations) {
  bson_t array;
  bson_append_array_begin(parent, "annotations", -1, &array);
  for (std::size_t i = 0; i < annotations.size(); ++i) {
    const Annotation& a = annotations[i];
    bson_t doc;
    bson_append_document_begin(&array, Key(i).c_str(), -1, &doc);
    bson_append_int64(&doc, "id", -1, static_cast<std::int64_t>(a.id));
    const std::string_view type = a.value->type_name();
    bson_append_utf8(&doc, "type", -1, type.data(), static_cast<int>(type.size()));
    bson_append_int32(&doc, "type_version", -1, a.value->type_version());
    bson_append_utf8(&doc, "annotator", -1, a.annotator.data(), static_cast<int>(a.annotator.size()));
    bson_append_double(&doc, "confidence", -1, a.confidence);
    if (const auto* opaque = dynamic_cast<const OpaqueFeatureStructure*>(a.value.get())) {
      bson_t raw;
      if (!bson_init_static(&raw, opaque->features_bson().data(), opaque->features_bson().size())) {
        throw TypeError(std::string(type) + ": kept features are not a BSON document");
      }
      bson_append_document(&doc, "features", -1, &raw);
    } else {
      bson_t features;
      bson_append_document_begin(&doc, "features", -1, &features);
      // Encoding only reads; the visitor interface is shared with decoding.
      WriteFeatures(&features, const_cast<FeatureStructure&>(*a.value));
      bson_append_document_end(&doc, &features);
    }
    bson_append_document_end(&array, &doc);
  }
  bson_append_array_end(parent, &array);
}

void AppendHypothesis(bson_t* array, const std::string& key, const Hypothesis& h,
                      const std::vector<Annotation>& annotations) {
  bson_t hd;
  bson_append_document_begin(array, key.c_str(), -1, &hd);
  bson_append_utf8(&hd, "id", -1, h.id().data(), static_cast<int>(h.id().size()));
  bson_t roi;
  bson_append_array_begin(&hd, "roi", -1, &roi);
  const int values[4] = {h.roi().x, h.roi().y, h.roi().width, h.roi().height};
  for (int k = 0; k < 4; ++k) bson_append_int32(&roi, Key(static_cast<std::size_t>(k)).c_str(), -1, values[k]);
  bson_append_array_end(&hd, &roi);
  AppendBlob(&hd, "indices", ScalarType::kInt32, {static_cast<std::int64_t>(h.indices().size())},
             reinterpret_cast<const std::uint8_t*>(h.indices().data()), h.indices().size() * sizeof(int));
  AppendAnnotations(&hd, annotations);
  bson_append_document_end(array, &hd);
}

void AppendPipeline(bson_t* d, const SceneInfo& info) {
  bson_t pipeline;
  bson_append_document_begin(d, "pipeline", -1, &pipeline);
  bson_append_utf8(&pipeline, "name", -1, info.pipeline.data(), static_cast<int>(info.pipeline.size()));
  bson_append_utf8(&pipeline, "file", -1, info.pipeline_file.data(), static_cast<int>(info.pipeline_file.size()));
  bson_append_utf8(&pipeline, "percas_version", -1, LibraryVersion(), -1);
  bson_t timings;
  bson_append_document_begin(&pipeline, "timings_ms", -1, &timings);
  for (const auto& t : info.timings) bson_append_double(&timings, t.step.c_str(), static_cast<int>(t.step.size()), t.ms);
  bson_append_document_end(&pipeline, &timings);
  bson_append_document_end(d, &pipeline);
}

// ------------------------------------------------------------ decoding

Image ReadImage(const bson_iter_t& it, const std::string& path) {
  const bson_iter_t doc = Recurse(it, false, path);
  const auto width = ReadInteger(RequireField(doc, "width", path), path + ".width");
  const auto height = ReadInteger(RequireField(doc, "height", path), path + ".height");
  const std::string format = ReadString(RequireField(doc, "format", path), path + ".format");
  PixelFormat pf;
  if (format == PixelFormatName(PixelFormat::kRgb8)) {
    pf = PixelFormat::kRgb8;
  } else if (format == PixelFormatName(PixelFormat::kMono16)) {
    pf = PixelFormat::kMono16;
  } else if (format == PixelFormatName(PixelFormat::kMonoF32)) {
    pf = PixelFormat::kMonoF32;
  } else {
    throw TypeError(path + ".format: unknown pixel format '" + format + "'");
  }
  if (width < 0 || height < 0 || width > 65536 || height > 65536) {
    throw TypeError(path + ": " + std::to_string(width) + "×" + std::to_string(height) + " is not an image size");
  }
  const Blob blob = ReadBlob(RequireField(doc, "pixels", path), path + ".pixels");
  const std::uint64_t expected = static_cast<std::uint64_t>(width) * static_cast<std::uint64_t>(height) *
                                 static_cast<std::uint64_t>(BytesPerPixel(pf));
  // Checked before allocating: a corrupt size must not ask for gigabytes.
  if (blob.encoding == "raw" && blob.size != expected) {
    throw TypeError(path + ".pixels: " + std::to_string(blob.size) + " bytes for a " + std::to_string(width) + "×" +
                    std::to_string(height) + " " + format + " image");
  }
  if (blob.encoding == "png" && expected > (std::uint64_t{1} << 30)) {
    throw TypeError(path + ": " + std::to_string(width) + "×" + std::to_string(height) + " is too large");
  }
  Image image(static_cast<int>(width), static_cast<int>(height), pf);
  if (blob.encoding == "raw") {
    std::copy_n(blob.data, blob.size, image.data());  // size checked above
  } else if (blob.encoding == "png") {
    // OpenCV decodes whatever format the bytes are in, at the size they
    // announce: an imported document must hold a PNG of the declared size.
    const auto png_size = io_detail::PngSize(blob.data, blob.size);
    if (!png_size || std::int64_t{png_size->first} != width || std::int64_t{png_size->second} != height) {
      throw TypeError(path + ".pixels: not a PNG of " + std::to_string(width) + "×" + std::to_string(height) +
                      " pixels");
    }
    const cv::Mat encoded(1, static_cast<int>(blob.size), CV_8U, const_cast<std::uint8_t*>(blob.data));
    cv::Mat decoded;
    try {
      decoded = cv::imdecode(encoded, cv::IMREAD_UNCHANGED);
    } catch (const cv::Exception& e) {
      throw TypeError(path + ".pixels: the PNG cannot be decoded: " + e.err);
    }
    const int type = pf == PixelFormat::kRgb8 ? CV_8UC3 : CV_16UC1;
    if (decoded.empty() || decoded.cols != width || decoded.rows != height || decoded.type() != type) {
      throw TypeError(path + ".pixels: the PNG does not decode to a " + std::to_string(width) + "×" +
                      std::to_string(height) + " " + format + " image");
    }
    if (pf == PixelFormat::kRgb8) cv::cvtColor(decoded, decoded, cv::COLOR_BGR2RGB);
    for (int y = 0; y < decoded.rows; ++y) {
      std::copy_n(decoded.ptr<std::uint8_t>(y), image.row_bytes(), image.row<std::uint8_t>(y));
    }
  } else {
    throw TypeError(path + ".pixels.encoding: '" + blob.encoding + "' (expected raw or png)");
  }
  return image;
}

template <class T>
void ReadArrayInto(const bson_iter_t& doc, const char* key, const std::string& path, ScalarType dtype,
                   std::int64_t elements_per_point, std::size_t points, std::vector<T>& out) {
  const Blob blob = ReadBlob(RequireField(doc, key, path), path + "." + key);
  const std::string where = path + "." + key;
  if (blob.dtype != dtype) throw TypeError(where + ": dtype " + std::string(ScalarTypeName(blob.dtype)));
  if (blob.encoding != "raw") throw TypeError(where + ": encoding '" + blob.encoding + "' is not raw");
  if (blob.size != points * elements_per_point * ScalarTypeSize(dtype)) {
    throw TypeError(where + ": " + std::to_string(blob.size) + " bytes for " + std::to_string(points) + " points");
  }
  out.resize(points);
  std::memcpy(static_cast<void*>(out.data()), blob.data, blob.size);
}

PointCloud ReadCloud(const bson_iter_t& it, const std::string& path, const Cas& cas) {
  const bson_iter_t doc = Recurse(it, false, path);
  const auto width = ReadInteger(RequireField(doc, "width", path), path + ".width");
  const auto height = ReadInteger(RequireField(doc, "height", path), path + ".height");
  if (width < 0 || height < 0 || width * height > (std::int64_t{1} << 32)) {
    throw TypeError(path + ": " + std::to_string(width) + "×" + std::to_string(height) + " is not a cloud size");
  }
  bson_iter_t field;
  PointCloud cloud;
  if (FindField(doc, "positions_from", &field)) {
    const std::string from = ReadString(field, path + ".positions_from");
    if (from != "depth") throw TypeError(path + ".positions_from: '" + from + "' (expected depth)");
    if (!cas.depth() || !cas.intrinsics()) {
      throw TypeError(path + ".positions_from: depth, but the scene has no depth image and intrinsics");
    }
    try {
      cloud = CloudFromDepth(*cas.depth(), *cas.intrinsics());
    } catch (const Error& e) {
      throw TypeError(path + ".positions_from: " + e.what());
    }
    if (cloud.width() != width || cloud.height() != height) {
      throw TypeError(path + ": " + std::to_string(width) + "×" + std::to_string(height) +
                      ", but its depth image gives " + std::to_string(cloud.width()) + "×" +
                      std::to_string(cloud.height()));
    }
  } else {
    // Checked before allocating: a corrupt size must not ask for gigabytes.
    const Blob positions = ReadBlob(RequireField(doc, "positions", path), path + ".positions");
    if (static_cast<std::uint64_t>(positions.size) != static_cast<std::uint64_t>(width) * static_cast<std::uint64_t>(height) * 12) {
      throw TypeError(path + ".positions: " + std::to_string(positions.size) + " bytes for " + std::to_string(width) +
                      "×" + std::to_string(height) + " points");
    }
    cloud = PointCloud(static_cast<int>(width), static_cast<int>(height));
    ReadArrayInto(doc, "positions", path, ScalarType::kFloat32, 3, cloud.size(), cloud.positions());
  }
  const std::size_t n = cloud.size();
  if (FindField(doc, "colors_from", &field)) {
    const std::string from = ReadString(field, path + ".colors_from");
    if (from != "color") throw TypeError(path + ".colors_from: '" + from + "' (expected color)");
    if (!cas.color() || cas.color()->format() != PixelFormat::kRgb8 ||
        static_cast<std::size_t>(cas.color()->width()) * static_cast<std::size_t>(cas.color()->height()) != n) {
      throw TypeError(path + ".colors_from: color, but the scene has no RGB colour image of " + std::to_string(n) +
                      " pixels");
    }
    ColorsFromImage(*cas.color(), cloud.colors());
  }
  if (FindField(doc, "colors", &field)) ReadArrayInto(doc, "colors", path, ScalarType::kUInt8, 3, n, cloud.colors());
  if (FindField(doc, "normals", &field)) {
    cloud.EnableNormals();
    ReadArrayInto(doc, "normals", path, ScalarType::kFloat32, 3, n, cloud.normals());
  }
  if (FindField(doc, "labels", &field)) ReadArrayInto(doc, "labels", path, ScalarType::kUInt32, 1, n, cloud.labels());
  bson_iter_t attributes = Recurse(RequireField(doc, "attributes", path), false, path + ".attributes");
  const bson_iter_t attributes_doc = attributes;
  while (bson_iter_next(&attributes)) {
    const std::string name(bson_iter_key(&attributes), bson_iter_key_len(&attributes));
    ReadArrayInto(attributes_doc, name.c_str(), path + ".attributes", ScalarType::kFloat32, 1, n,
                  cloud.Attribute(name));
  }
  return cloud;
}

void ReadAnnotations(const bson_iter_t& parent, const std::string& path, const Registry& registry, Cas& cas,
                     Hypothesis* hypothesis) {
  bson_iter_t list = Recurse(RequireField(parent, "annotations", path), true, path + ".annotations");
  std::size_t index = 0;
  while (bson_iter_next(&list)) {
    const std::string where = path + ".annotations[" + std::to_string(index++) + "]";
    const bson_iter_t doc = Recurse(list, false, where);
    const std::int64_t id = ReadInteger(RequireField(doc, "id", where), where + ".id");
    const std::string type = ReadString(RequireField(doc, "type", where), where + ".type");
    const auto version = ReadInteger(RequireField(doc, "type_version", where), where + ".type_version");
    const std::string annotator = ReadString(RequireField(doc, "annotator", where), where + ".annotator");
    const double confidence = ReadNumber(RequireField(doc, "confidence", where), where + ".confidence");
    const bson_iter_t features_field = RequireField(doc, "features", where);
    const bson_iter_t features = Recurse(features_field, false, where + ".features");
    if (id <= 0) throw TypeError(where + ".id: " + std::to_string(id) + " is not an annotation id");
    std::unique_ptr<FeatureStructure> value;
    const TypeInfo* info = registry.FindType(type);
    if (info && info->version == version) {
      value = info->create();
      ReadFeatures(features, *value, where + ".features(" + type + ")");
    } else {
      std::uint32_t length = 0;
      const std::uint8_t* raw = nullptr;
      bson_iter_document(&features_field, &length, &raw);
      value = std::make_unique<OpaqueFeatureStructure>(type, static_cast<int>(version),
                                                       std::vector<std::uint8_t>(raw, raw + length));
    }
    try {
      cas.Restore(std::move(value), static_cast<std::uint64_t>(id), annotator, static_cast<float>(confidence),
                  hypothesis);
    } catch (const TypeError&) {
      throw;
    } catch (const Error& e) {
      throw TypeError(where + ": " + e.what());
    }
  }
}

Hypothesis& ReadHypothesis(const bson_iter_t& it, const std::string& where, const Registry& registry, Cas& cas) {
  const std::size_t points = cas.cloud() ? cas.cloud()->size() : 0;
  const bson_iter_t hd = Recurse(it, false, where);
  const std::string id = ReadString(RequireField(hd, "id", where), where + ".id");
  bson_iter_t roi_values = Recurse(RequireField(hd, "roi", where), true, where + ".roi");
  int roi[4] = {0, 0, 0, 0};
  int k = 0;
  while (bson_iter_next(&roi_values)) {
    if (k >= 4) throw TypeError(where + ".roi: more than 4 numbers");
    const auto v = ReadInteger(roi_values, where + ".roi");
    if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max()) {
      throw TypeError(where + ".roi: out of range");
    }
    roi[k++] = static_cast<int>(v);
  }
  if (k != 4) throw TypeError(where + ".roi: expected [x, y, width, height]");
  std::vector<int> indices;
  ReadArrayInto(hd, "indices", where, ScalarType::kInt32, 1,
                ReadBlob(RequireField(hd, "indices", where), where + ".indices").size / sizeof(int), indices);
  for (int i : indices) {
    if (i < 0 || static_cast<std::size_t>(i) >= points) {
      throw TypeError(where + ".indices: point " + std::to_string(i) + " is outside the cloud of " +
                      std::to_string(points));
    }
  }
  Hypothesis& hypothesis = cas.RestoreHypothesis(id, std::move(indices), Roi{roi[0], roi[1], roi[2], roi[3]});
  ReadAnnotations(hd, where, registry, cas, &hypothesis);
  return hypothesis;
}

}  // namespace

std::vector<std::uint8_t> EncodeSceneLayer(const Cas& cas, const SceneInfo& info) {
  if (!cas.origin()) throw Error("EncodeSceneLayer: the CAS was not loaded from a memory");
  const auto& origin = *cas.origin();
  OwnedBson doc;
  bson_t* d = doc.get();
  AppendObjectId(d, "_id", info.id.empty() ? bson_detail::NewObjectIdHex() : info.id, "layer id");
  bson_append_utf8(d, "format", -1, "percas.scene_layer", -1);
  bson_append_int32(d, "format_version", -1, kSceneFormatVersion);
  AppendObjectId(d, "scene_id", origin.scene_id, "scene id");
  AppendPipeline(d, info);
  const std::int64_t stored_at = info.stored_at_ns ? info.stored_at_ns : SystemClockNs();
  bson_append_date_time(d, "stored_at", -1, stored_at / 1000000);
  bson_append_int64(d, "stored_at_ns", -1, stored_at);
  const auto is_new = [&](const Annotation& a) { return a.id > origin.last_annotation_id; };
  const auto new_of = [&](const std::vector<Annotation>& all) {
    std::vector<Annotation> out;
    for (const auto& a : all) {
      if (is_new(a)) out.push_back(Annotation{a.id, a.annotator, a.confidence, a.value->Clone()});
    }
    return out;
  };
  AppendAnnotations(d, new_of(cas.scene_annotations()));
  bson_t stored, added;
  bson_append_array_begin(d, "hypotheses", -1, &stored);
  std::size_t k = 0, i = 0;
  for (const auto& h : cas.hypotheses()) {
    if (i++ >= origin.hypotheses) break;
    auto annotations = new_of(h.annotations());
    if (annotations.empty()) continue;
    bson_t hd;
    bson_append_document_begin(&stored, Key(k++).c_str(), -1, &hd);
    bson_append_utf8(&hd, "id", -1, h.id().data(), static_cast<int>(h.id().size()));
    AppendAnnotations(&hd, annotations);
    bson_append_document_end(&stored, &hd);
  }
  bson_append_array_end(d, &stored);
  bson_append_array_begin(d, "new_hypotheses", -1, &added);
  k = 0;
  i = 0;
  for (const auto& h : cas.hypotheses()) {
    if (i++ < origin.hypotheses) continue;
    AppendHypothesis(&added, Key(k++), h, h.annotations());
  }
  bson_append_array_end(d, &added);
  return doc.Bytes();
}

void ApplySceneLayer(Cas& cas, const std::uint8_t* data, std::size_t size, const Registry& registry) {
  bson_t doc;
  InitStaticChecked(&doc, data, size, "scene layer");
  bson_iter_t root;
  if (!bson_iter_init(&root, &doc)) throw TypeError("scene layer: unreadable");
  const std::string format = ReadString(RequireField(root, "format", ""), "format");
  if (format != "percas.scene_layer") throw TypeError("format: '" + format + "' is not a percas scene layer");
  ReadAnnotations(root, "", registry, cas, nullptr);
  bson_iter_t stored = Recurse(RequireField(root, "hypotheses", ""), true, "hypotheses");
  std::size_t n = 0;
  while (bson_iter_next(&stored)) {
    const std::string where = "hypotheses[" + std::to_string(n++) + "]";
    const bson_iter_t hd = Recurse(stored, false, where);
    const std::string id = ReadString(RequireField(hd, "id", where), where + ".id");
    Hypothesis* target = nullptr;
    for (auto& h : cas.hypotheses()) {
      if (h.id() == id) target = &h;
    }
    if (!target) throw TypeError(where + ".id: the scene has no hypothesis '" + id + "'");
    ReadAnnotations(hd, where, registry, cas, target);
  }
  bson_iter_t added = Recurse(RequireField(root, "new_hypotheses", ""), true, "new_hypotheses");
  n = 0;
  while (bson_iter_next(&added)) ReadHypothesis(added, "new_hypotheses[" + std::to_string(n++) + "]", registry, cas);
}

std::vector<std::uint8_t> EncodeScene(const Cas& cas, const SceneInfo& info, const SceneCodecOptions& options) {
  // The blobs dominate the size; 64 kB more covers the rest of most scenes.
  std::size_t expected = 65536;
  if (cas.color()) expected += cas.color()->byte_size();
  if (cas.depth()) expected += cas.depth()->byte_size();
  CloudReferences references;
  if (cas.cloud()) {
    references = FindCloudReferences(cas);
    const auto& c = *cas.cloud();
    expected += c.size() * ((references.positions_from_depth ? 0 : 12) +
                            (c.has_colors() && !references.colors_from_color ? 3 : 0) +
                            (c.has_normals() && options.store_normals ? 12 : 0) +
                            (c.has_labels() && options.store_labels ? 4 : 0) + 4 * c.attributes().size());
  }
  for (const auto& h : cas.hypotheses()) expected += h.indices().size() * 4 + 1024;
  VectorBson doc(expected);
  bson_t* d = doc.get();
  if (!info.id.empty()) AppendObjectId(d, "_id", info.id, "scene id");
  bson_append_utf8(d, "format", -1, kSceneFormat, -1);
  bson_append_int32(d, "format_version", -1, kSceneFormatVersion);
  const std::int64_t stored_at = info.stored_at_ns ? info.stored_at_ns : SystemClockNs();

  FrameRecord record = FrameRecord::Of(cas);
  bson_t frame;
  bson_append_document_begin(d, "frame", -1, &frame);
  WriteStruct(&frame, record);
  // A datetime beside the exact nanoseconds: what MongoDB range queries and TTL indexes use.
  bson_append_date_time(&frame, "stamp", -1, (cas.stamp_ns() ? cas.stamp_ns() : stored_at) / 1000000);
  bson_append_document_end(d, &frame);

  AppendPipeline(d, info);
  bson_append_date_time(d, "stored_at", -1, stored_at / 1000000);
  bson_append_int64(d, "stored_at_ns", -1, stored_at);

  bson_t views;
  bson_append_document_begin(d, "views", -1, &views);
  if (cas.color()) AppendImage(&views, "color", *cas.color(), options.png_images);
  if (cas.depth()) AppendImage(&views, "depth", *cas.depth(), options.png_images);
  if (cas.cloud()) AppendCloud(&views, *cas.cloud(), references, options);
  if (cas.intrinsics()) {
    CameraIntrinsics k = *cas.intrinsics();  // a copy: the visitor takes it mutably
    AppendStruct(&views, "intrinsics", k);
  }
  if (cas.camera_to_world()) {
    PoseRecord pose = PoseRecord::Of(*cas.camera_to_world());
    WriteStruct(&views, pose);
  }
  bson_append_document_end(d, &views);

  AppendAnnotations(d, cas.scene_annotations());
  bson_t hypotheses;
  bson_append_array_begin(d, "hypotheses", -1, &hypotheses);
  std::size_t i = 0;
  for (const auto& h : cas.hypotheses()) AppendHypothesis(&hypotheses, Key(i++), h, h.annotations());
  bson_append_array_end(d, &hypotheses);
  return doc.Release();
}

DecodedScene DecodeScene(const std::uint8_t* data, std::size_t size, const Registry& registry) {
  bson_t doc;
  InitStaticChecked(&doc, data, size, "scene document");
  bson_iter_t root;
  if (!bson_iter_init(&root, &doc)) throw TypeError("scene document: unreadable");
  const std::string format = ReadString(RequireField(root, "format", ""), "format");
  if (format != kSceneFormat) throw TypeError("format: '" + format + "' is not a percas scene");
  const auto version = ReadInteger(RequireField(root, "format_version", ""), "format_version");
  if (version < kOldestSceneFormatVersion || version > kSceneFormatVersion) {
    throw TypeError("format_version: " + std::to_string(version) + " (this percas reads versions " +
                    std::to_string(kOldestSceneFormatVersion) + " to " + std::to_string(kSceneFormatVersion) + ")");
  }
  DecodedScene out;
  Cas& cas = out.cas;
  bson_iter_t id_field;
  if (FindField(root, "_id", &id_field)) {
    if (!BSON_ITER_HOLDS_OID(&id_field)) throw TypeError("_id: a scene id is an ObjectId");
    out.info.id = ObjectIdHex(*bson_iter_oid(&id_field));
  }
  FrameRecord record;
  ReadStruct(Recurse(RequireField(root, "frame", ""), false, "frame"), record, "frame", OtherFields::kAllowed);
  record.ApplyTo(cas);

  const bson_iter_t pipeline = Recurse(RequireField(root, "pipeline", ""), false, "pipeline");
  out.info.pipeline = ReadString(RequireField(pipeline, "name", "pipeline"), "pipeline.name");
  out.info.pipeline_file = ReadString(RequireField(pipeline, "file", "pipeline"), "pipeline.file");
  out.info.percas_version = ReadString(RequireField(pipeline, "percas_version", "pipeline"), "pipeline.percas_version");
  bson_iter_t timings = Recurse(RequireField(pipeline, "timings_ms", "pipeline"), false, "pipeline.timings_ms");
  while (bson_iter_next(&timings)) {
    const std::string step(bson_iter_key(&timings), bson_iter_key_len(&timings));
    out.info.timings.push_back({step, ReadNumber(timings, "pipeline.timings_ms." + step)});
  }
  out.info.stored_at_ns = ReadInteger(RequireField(root, "stored_at_ns", ""), "stored_at_ns");

  const bson_iter_t views = Recurse(RequireField(root, "views", ""), false, "views");
  bson_iter_t field;
  if (FindField(views, "color", &field)) cas.color() = ReadImage(field, "views.color");
  if (FindField(views, "depth", &field)) cas.depth() = ReadImage(field, "views.depth");
  if (FindField(views, "intrinsics", &field)) {
    CameraIntrinsics intrinsics;
    ReadStruct(Recurse(field, false, "views.intrinsics"), intrinsics, "views.intrinsics");
    cas.intrinsics() = intrinsics;
  }
  // After the images and intrinsics: a cloud may be stored as a reference to them.
  if (FindField(views, "cloud", &field)) cas.cloud() = ReadCloud(field, "views.cloud", cas);
  if (FindField(views, "camera_to_world", &field)) {
    PoseRecord pose;
    ReadStruct(views, pose, "views", OtherFields::kAllowed);
    cas.camera_to_world() = pose.Pose();
  }

  ReadAnnotations(root, "", registry, cas, nullptr);
  bson_iter_t hypotheses = Recurse(RequireField(root, "hypotheses", ""), true, "hypotheses");
  std::size_t h = 0;

  while (bson_iter_next(&hypotheses)) {
    ReadHypothesis(hypotheses, "hypotheses[" + std::to_string(h++) + "]", registry, cas);
  }
  return out;
}

std::vector<std::uint8_t> EncodeFeatures(FeatureStructure& value) {
  OwnedBson doc;
  WriteFeatures(doc.get(), value);
  return doc.Bytes();
}

void DecodeFeatures(const std::uint8_t* data, std::size_t size, FeatureStructure& value) {
  bson_t doc;
  const std::string name(value.type_name());
  InitStaticChecked(&doc, data, size, name);
  bson_iter_t it;
  if (!bson_iter_init(&it, &doc)) throw TypeError(name + ": unreadable");
  ReadFeatures(it, value, name);
}

std::string BsonToJson(const std::uint8_t* data, std::size_t size) {
  bson_t doc;
  InitStaticChecked(&doc, data, size, "document");
  std::size_t length = 0;
  char* json = bson_as_relaxed_extended_json(&doc, &length);
  if (!json) throw TypeError("document: cannot be shown as JSON");
  std::string out(json, length);
  bson_free(json);
  return out;
}

}  // namespace percas
