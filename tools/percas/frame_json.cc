#include "frame_json.h"

#include <nlohmann/json.hpp>
#include <algorithm>
#include <cmath>
#include <limits>

#include "percas/error.h"
#include "percas/typesystem/color_labels.h"
#include "percas/typesystem/model_recognition.h"
#include "percas/typesystem/object_identity.h"
#include "percas/typesystem/oriented_box.h"
#include "percas/typesystem/plane.h"
#include "percas/typesystem/semantic_location.h"
#include "percas/typesystem/shape_label.h"
#include "percas/typesystem/size_label.h"
#include "percas/types/feature_json.h"

namespace percas {
namespace {

using json = nlohmann::ordered_json;

json AnnotationJson(const Annotation& a) {
  json out{{"id", a.id}, {"annotator", a.annotator}, {"confidence", a.confidence}};
  out["features"] = json::parse(FeaturesToJson(*a.value));
  return out;
}

// {type name: [annotation, ...]} for every annotation not already shown.
json AnnotationsByType(const std::vector<Annotation>& annotations, std::string_view skip_type) {
  json out = json::object();
  for (const auto& a : annotations) {
    if (a.value->type_name() == skip_type) continue;
    out[std::string(a.value->type_name())].push_back(AnnotationJson(a));
  }
  return out;
}

// A JSON number as the integer type T, or an Error naming `where`
// (nlohmann's get<T> casts a double outside T's range: undefined behaviour).
template <class T>
T WholeNumber(const json& v, const std::string& where) {
  using Limits = std::numeric_limits<T>;
  if (v.is_number_unsigned()) {
    const auto x = v.get<std::uint64_t>();
    if (x <= static_cast<std::uint64_t>(Limits::max())) return static_cast<T>(x);
  } else if (v.is_number_integer()) {
    const auto x = v.get<std::int64_t>();
    if ((Limits::is_signed || x >= 0) && x >= static_cast<std::int64_t>(Limits::min()) &&
        (x < 0 || static_cast<std::uint64_t>(x) <= static_cast<std::uint64_t>(Limits::max()))) {
      return static_cast<T>(x);
    }
  } else if (v.is_number_float()) {
    const double d = v.get<double>();
    // max + 1 is exact in a double for every integer width (a power of two).
    if (std::isfinite(d) && d == std::floor(d) && d >= static_cast<double>(Limits::min()) &&
        d < static_cast<double>(Limits::max()) + 1.0) {
      return static_cast<T>(d);
    }
  } else {
    throw Error(where + ": expected an integer, not " + v.type_name());
  }
  throw Error(where + ": " + v.dump() + " is not an integer in [" + std::to_string(Limits::min()) + ", " +
              std::to_string(Limits::max()) + "]");
}

// A finite number that fits a float, or `fallback` when absent.
float FloatNumber(const json& object, const char* key, float fallback, const std::string& where) {
  if (!object.contains(key)) return fallback;
  const json& v = object[key];
  const double d = v.is_number() ? v.get<double>() : std::numeric_limits<double>::quiet_NaN();
  if (!std::isfinite(d) || std::abs(d) > static_cast<double>(std::numeric_limits<float>::max())) {
    throw Error(where + "." + key + ": " + v.dump() + " is not a finite number");
  }
  return static_cast<float>(d);
}

json Vec(const Eigen::Vector3f& v) { return json::array({v.x(), v.y(), v.z()}); }

json ObjectJson(const Hypothesis& h) {
  json out;
  out["id"] = h.id();
  out["points"] = h.indices().size();
  out["roi"] = json::array({h.roi().x, h.roi().y, h.roi().width, h.roi().height});
  if (const auto* box = h.Find<OrientedBox>()) {
    out["centroid"] = Vec(box->centroid);
    out["extent"] = Vec(box->extent);
    out["pose"] = {{"position", Vec(box->position)},
                   {"orientation", json::array({box->orientation[0], box->orientation[1],
                                                box->orientation[2], box->orientation[3]})}};
  }
  if (const auto* colors = h.Find<ColorLabels>()) {
    json names = json::array();
    for (auto c : colors->colors) names.push_back(std::string(EnumName(c)));
    out["color"] = std::move(names);
  }
  if (const auto* shape = h.Find<ShapeLabel>()) out["shape"] = std::string(EnumName(shape->shape));
  if (const auto* size = h.Find<SizeLabel>()) out["size"] = std::string(EnumName(size->size));
  if (const auto* location = h.Find<SemanticLocation>()) out["location"] = location->location;
  if (const auto* r = h.Find<ModelRecognition>()) {
    out["recognition"] = {{"model", r->model},
                          {"score", r->score},
                          {"pose",
                           {{"position", {r->position.x(), r->position.y(), r->position.z()}},
                            {"orientation", {r->orientation.x(), r->orientation.y(), r->orientation.z(), r->orientation.w()}}}}};
  }
  const auto* identity = h.Find<ObjectIdentity>();
  out["identity"] = identity ? json(identity->object_id) : json(nullptr);
  out["annotations"] = AnnotationsByType(h.annotations(), {});
  return out;
}

}  // namespace

std::string FrameToJsonLine(const Cas& cas, const FrameResult& result) {
  json out;
  out["frame"] = cas.frame_index();
  out["source"] = cas.source();
  out["stamp_ns"] = cas.stamp_ns();
  json timing = json::object();
  timing["total"] = result.total_ms;
  for (const auto& t : result.timings) timing[t.step] = t.ms;
  out["timing_ms"] = std::move(timing);
  if (result.dropped) {
    out["dropped"] = {{"by", result.dropped_by}, {"reason", result.drop_reason}};
  }
  if (!result.failures.empty()) {
    json failures = json::array();
    for (const auto& f : result.failures) failures.push_back({{"step", f.step}, {"message", f.message}});
    out["failures"] = std::move(failures);
  }
  if (!cas.warnings().empty()) {
    json warnings = json::array();
    for (const auto& w : cas.warnings()) warnings.push_back({{"step", w.step}, {"message", w.message}});
    out["warnings"] = std::move(warnings);
  }

  json planes = json::array();
  for (const auto& a : cas.scene_annotations()) {
    if (a.value->type_name() == Plane::kTypeName) planes.push_back(AnnotationJson(a));
  }
  out["planes"] = std::move(planes);
  out["annotations"] = AnnotationsByType(cas.scene_annotations(), Plane::kTypeName);

  json objects = json::array();
  for (const auto& h : cas.hypotheses()) objects.push_back(ObjectJson(h));
  out["objects"] = std::move(objects);
  // Non-finite floats become null rather than invalid JSON.
  return out.dump(-1, ' ', false, json::error_handler_t::replace);
}

namespace {

// Restores {type: [{id, annotator, confidence, features}]} onto the scene or a hypothesis.
std::size_t RestoreAnnotations(const json& by_type, const Registry& registry, Cas& cas, Hypothesis* h,
                               const std::string& where) {
  std::size_t skipped = 0;
  if (!by_type.is_object()) throw Error(where + ": expected an object of annotation lists by type");
  for (const auto& [type, list] : by_type.items()) {
    if (!registry.FindType(type)) {
      skipped += list.is_array() ? list.size() : 1;
      continue;
    }
    if (!list.is_array()) throw Error(where + "." + type + ": expected a list of annotations");
    for (const auto& a : list) {
      if (!a.is_object() || !a.contains("id") || !a.contains("features")) {
        throw Error(where + "." + type + ": an annotation without id or features");
      }
      auto value = registry.CreateType(type);
      FeaturesFromJson(a["features"].dump(), *value);
      cas.Restore(std::move(value), WholeNumber<std::uint64_t>(a["id"], where + "." + type + ".id"),
                  a.value("annotator", std::string()), FloatNumber(a, "confidence", 1.0f, where + "." + type), h);
    }
  }
  return skipped;
}

}  // namespace

std::size_t RestoreFrameJson(const std::string& line, const Registry& registry, const Image* mask, Cas& cas) {
  json doc;
  try {
    doc = json::parse(line);
  } catch (const json::exception& e) {
    throw Error(std::string("not a JSON line: ") + e.what());
  }
  std::size_t skipped = 0;
  try {
    json planes = json::object();
    planes[std::string(Plane::kTypeName)] = doc.value("planes", json::array());
    skipped += RestoreAnnotations(planes, registry, cas, nullptr, "planes");
    skipped += RestoreAnnotations(doc.value("annotations", json::object()), registry, cas, nullptr, "annotations");
    const json objects = doc.value("objects", json::array());
    if (!objects.is_array()) throw Error("objects: expected a list");
    std::vector<std::vector<int>> points(objects.size());
    if (mask && mask->format() == PixelFormat::kMono16) {
      const auto* px = reinterpret_cast<const std::uint16_t*>(mask->data());
      const std::size_t n = static_cast<std::size_t>(mask->width()) * static_cast<std::size_t>(mask->height());
      for (std::size_t i = 0; i < n; ++i) {
        if (px[i] > 0 && px[i] <= points.size()) points[px[i] - 1].push_back(static_cast<int>(i));
      }
    }
    for (std::size_t k = 0; k < objects.size(); ++k) {
      const json& o = objects[k];
      const std::string where = "objects[" + std::to_string(k) + "]";
      Roi roi;
      if (o.contains("roi")) {
        const json& r = o["roi"];
        if (!r.is_array() || r.size() != 4) throw Error(where + ".roi: expected [x, y, width, height]");
        roi = Roi{WholeNumber<int>(r[0], where + ".roi[0]"), WholeNumber<int>(r[1], where + ".roi[1]"),
                  WholeNumber<int>(r[2], where + ".roi[2]"), WholeNumber<int>(r[3], where + ".roi[3]")};
      }
      Hypothesis& h = cas.RestoreHypothesis(o.value("id", "h" + std::to_string(k)), std::move(points[k]), roi);
      skipped += RestoreAnnotations(o.value("annotations", json::object()), registry, cas, &h, where + ".annotations");
    }
  } catch (const json::exception& e) {
    throw Error(std::string("unexpected value: ") + e.what());
  }
  return skipped;
}

Image ObjectMask(const Cas& cas) {
  const auto& cloud = cas.RequireCloud();
  Image mask(cloud.width(), cloud.height(), PixelFormat::kMono16);
  auto* px = reinterpret_cast<std::uint16_t*>(mask.data());
  std::fill_n(px, cloud.size(), std::uint16_t{0});
  const auto n = static_cast<int>(cloud.size());
  std::uint16_t k = 0;
  for (const auto& h : cas.hypotheses()) {
    ++k;
    for (int i : h.indices()) {
      if (i >= 0 && i < n) px[i] = k;
    }
  }
  return mask;
}

}  // namespace percas
