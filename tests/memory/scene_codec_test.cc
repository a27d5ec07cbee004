#include "percas/memory/scene_codec.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "percas/cas/depth_cloud.h"
#include "percas/error.h"
#include "percas/memory/opaque_feature_structure.h"
#include "percas/registry.h"
#include "percas/types/feature_json.h"
#include "percas/typesystem/color_labels.h"
#include "percas/typesystem/plane.h"
#include "support/test_support.h"

namespace percas {
namespace {

// Fills every feature of a type with seeded values that differ from the
// defaults: enums pick a random name, arrays get 1-3 elements, numeric
// arrays a random dtype and shape.
class RandomFiller final : public FeatureVisitor {
 public:
  explicit RandomFiller(std::uint32_t seed) : rng_(seed) {}
  void VisitScalar(const Feature&, ScalarType type, void* v) override {
    const auto r = rng_();
    switch (type) {
      case ScalarType::kBool: *static_cast<bool*>(v) = r & 1; break;
      case ScalarType::kInt8: *static_cast<std::int8_t*>(v) = static_cast<std::int8_t>(r); break;
      case ScalarType::kUInt8: *static_cast<std::uint8_t*>(v) = static_cast<std::uint8_t>(r); break;
      case ScalarType::kInt16: *static_cast<std::int16_t*>(v) = static_cast<std::int16_t>(r); break;
      case ScalarType::kUInt16: *static_cast<std::uint16_t*>(v) = static_cast<std::uint16_t>(r); break;
      case ScalarType::kInt32: *static_cast<std::int32_t*>(v) = static_cast<std::int32_t>(r); break;
      case ScalarType::kUInt32: *static_cast<std::uint32_t*>(v) = r; break;
      case ScalarType::kInt64: *static_cast<std::int64_t*>(v) = -(static_cast<std::int64_t>(r) << 30); break;
      case ScalarType::kUInt64: *static_cast<std::uint64_t*>(v) = (std::uint64_t{r} << 32) | 0x80000000u; break;
      case ScalarType::kFloat32: *static_cast<float*>(v) = static_cast<float>(r) / 7.f; break;
      case ScalarType::kFloat64: *static_cast<double*>(v) = static_cast<double>(r) / 3.0; break;
    }
  }
  void VisitString(const Feature& f, std::string& value) override {
    value = std::string(f.name) + "-" + std::to_string(rng_() % 1000) + "-ü";
  }
  void VisitEnum(const Feature&, int& index, const std::vector<std::string_view>& names) override {
    index = static_cast<int>(rng_() % names.size());
  }
  void VisitMatrix(const Feature&, const MatrixRef& m) override {
    for (int i = 0; i < m.rows * m.cols; ++i) {
      if (m.scalar == ScalarType::kInt32) static_cast<std::int32_t*>(m.data)[i] = static_cast<std::int32_t>(rng_());
      if (m.scalar == ScalarType::kFloat32) static_cast<float*>(m.data)[i] = static_cast<float>(rng_()) / 11.f;
      if (m.scalar == ScalarType::kFloat64) static_cast<double*>(m.data)[i] = static_cast<double>(rng_()) / 13.0;
    }
  }
  void VisitArray(const Feature& f, ArrayAccess& array) override {
    array.resize(1 + rng_() % 3);
    for (std::size_t i = 0; i < array.size(); ++i) array.VisitElement(i, *this, f);
  }
  void VisitNumericArray(const Feature&, NumericArray& a) override {
    const ScalarType types[] = {ScalarType::kUInt8, ScalarType::kInt32, ScalarType::kFloat32, ScalarType::kFloat64};
    NumericArray filled(types[rng_() % 4], {static_cast<std::int64_t>(1 + rng_() % 4), 3});
    for (auto& b : filled.mutable_bytes()) b = static_cast<std::uint8_t>(rng_());
    a = std::move(filled);
  }
  void VisitStruct(const Feature&, StructAccess& value) override { value.Accept(*this); }
  void VisitReference(const Feature&, FsRef& ref) override { ref.id = 1 + rng_() % 5; }

 private:
  std::mt19937 rng_;
};

Cas FullFrame() {
  Cas cas = test::MakeCas(test::MakePlaneCloud(16, 12, 1.2f));
  auto& cloud = *cas.cloud();
  cloud.colors().resize(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) cloud.colors()[i] = {static_cast<std::uint8_t>(i), 20, 200};
  cloud.EnableNormals()[5] = {0, 0, -1};
  cloud.labels().assign(cloud.size(), 7);
  cloud.Attribute("curvature")[3] = 0.25f;
  cloud.positions()[4] = Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
  cas.color() = Image(16, 12, PixelFormat::kRgb8);
  for (std::size_t i = 0; i < cas.color()->byte_size(); ++i) cas.color()->data()[i] = static_cast<std::uint8_t>(i * 7);
  cas.depth() = Image(16, 12, PixelFormat::kMono16);
  for (int y = 0; y < 12; ++y) {
    for (int x = 0; x < 16; ++x) cas.depth()->row<std::uint16_t>(y)[x] = static_cast<std::uint16_t>(1000 + 37 * x + y);
  }
  CameraIntrinsics k;
  k.width = 16;
  k.height = 12;
  k.fx = k.fy = 13.125;
  k.cx = 7.5;
  k.cy = 5.5;
  cas.intrinsics() = k;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.rotate(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()));
  pose.translation() = Eigen::Vector3d(0.1, -2.0, 1.4);
  cas.camera_to_world() = pose;
  cas.set_frame_index(42);
  cas.set_frame_id("frame_0042");
  cas.set_source("/data/frame_0042.pcd");
  cas.set_stamp_ns(1765000000123456789);
  return cas;
}

std::string JsonOf(const Annotation& a) { return FeaturesToJson(*a.value); }

TEST(SceneCodec, EveryRegisteredTypeRoundTripsExactly) {
  const auto registry = test::RegistryWithTestPlugins();
  Cas cas = FullFrame();
  Hypothesis& h = cas.AddHypothesis({0, 1, 2, 17}, Roi{0, 0, 2, 2});
  std::uint32_t seed = 1;
  std::vector<std::string> names;
  for (const TypeInfo* type : registry->types()) {
    names.push_back(type->name);
    for (Hypothesis* target : {static_cast<Hypothesis*>(nullptr), &h}) {
      auto value = type->create();
      RandomFiller filler(seed++);
      value->Accept(filler);
      cas.set_producer("producer-" + type->name);
      cas.Annotate(std::move(value), 0.25f, target);
    }
  }
  ASSERT_GE(names.size(), 12u);
  SceneInfo info;
  info.pipeline = "tabletop";
  info.pipeline_file = "pipelines/tabletop.yaml";
  info.timings = {{"normals", 12.5}, {"planes", 3.25}};
  SceneCodecOptions everything;
  everything.store_normals = everything.store_labels = true;
  const auto bson = EncodeScene(cas, info, everything);
  const DecodedScene decoded = DecodeScene(bson, *registry);
  const Cas& back = decoded.cas;

  ASSERT_EQ(back.scene_annotations().size(), cas.scene_annotations().size());
  for (std::size_t i = 0; i < cas.scene_annotations().size(); ++i) {
    const auto &a = cas.scene_annotations()[i], &b = back.scene_annotations()[i];
    EXPECT_EQ(a.id, b.id);
    EXPECT_EQ(a.annotator, b.annotator);
    EXPECT_EQ(a.confidence, b.confidence);
    EXPECT_EQ(a.value->type_name(), b.value->type_name());
    EXPECT_EQ(JsonOf(a), JsonOf(b)) << a.value->type_name();
    EXPECT_EQ(dynamic_cast<const OpaqueFeatureStructure*>(b.value.get()), nullptr) << b.value->type_name();
  }
  ASSERT_EQ(back.hypotheses().size(), 1u);
  const Hypothesis& hb = back.hypotheses().front();
  EXPECT_EQ(hb.id(), "h0");
  EXPECT_EQ(hb.indices(), h.indices());
  EXPECT_EQ(hb.roi(), h.roi());
  ASSERT_EQ(hb.annotations().size(), h.annotations().size());
  for (std::size_t i = 0; i < h.annotations().size(); ++i) {
    EXPECT_EQ(JsonOf(h.annotations()[i]), JsonOf(hb.annotations()[i]));
  }

  // Views, bit for bit (NaN positions included).
  const auto& c0 = *cas.cloud();
  const auto& c1 = *back.cloud();
  ASSERT_EQ(c1.width(), 16);
  ASSERT_EQ(c1.height(), 12);
  EXPECT_EQ(std::memcmp(c0.positions().data(), c1.positions().data(), c0.size() * 12), 0);
  EXPECT_EQ(c0.colors(), c1.colors());
  EXPECT_EQ(std::memcmp(c0.normals().data(), c1.normals().data(), c0.size() * 12), 0);
  EXPECT_EQ(c0.labels(), c1.labels());
  EXPECT_EQ(c1.FindAttribute("curvature")->at(3), 0.25f);
  EXPECT_EQ(std::memcmp(cas.color()->data(), back.color()->data(), cas.color()->byte_size()), 0);
  EXPECT_EQ(std::memcmp(cas.depth()->data(), back.depth()->data(), cas.depth()->byte_size()), 0);
  EXPECT_EQ(back.intrinsics()->fx, 13.125);
  EXPECT_TRUE(back.camera_to_world()->matrix() == cas.camera_to_world()->matrix());
  EXPECT_EQ(back.frame_index(), 42u);
  EXPECT_EQ(back.frame_id(), "frame_0042");
  EXPECT_EQ(back.source(), "/data/frame_0042.pcd");
  EXPECT_EQ(back.stamp_ns(), 1765000000123456789);
  EXPECT_EQ(decoded.info.pipeline, "tabletop");
  ASSERT_EQ(decoded.info.timings.size(), 2u);
  EXPECT_EQ(decoded.info.timings[1].step, "planes");
  EXPECT_EQ(decoded.info.timings[1].ms, 3.25);

  // Stored again, the document is the same byte for byte.
  SceneInfo again = decoded.info;
  EXPECT_EQ(EncodeScene(back, again, everything), bson);
}

TEST(SceneCodec, DerivedNormalsAndLabelsAreStoredOnlyWhenAsked) {
  const Cas cas = FullFrame();
  const auto lean = EncodeScene(cas, {});
  SceneCodecOptions everything;
  everything.store_normals = everything.store_labels = true;
  const auto full = EncodeScene(cas, {}, everything);
  // The normals' and labels' bytes, and two blob headers.
  EXPECT_GE(full.size() - lean.size(), 192u * (12 + 4));
  EXPECT_LE(full.size() - lean.size(), 192u * (12 + 4) + 300);
  const auto back = DecodeScene(lean, Registry()).cas;
  EXPECT_FALSE(back.cloud()->has_normals());
  EXPECT_FALSE(back.cloud()->has_labels());
  EXPECT_EQ(back.cloud()->colors(), cas.cloud()->colors());
}

// The RGB-D source's frame: the cloud is the depth image back-projected and
// coloured by the colour image, so it is stored as references to them.
Cas RgbdFrame() {
  Cas cas = FullFrame();
  cas.cloud() = CloudFromDepth(*cas.depth(), *cas.intrinsics());
  ColorsFromImage(*cas.color(), cas.cloud()->colors());
  cas.depth()->row<std::uint16_t>(3)[5] = 0;  // no measurement: a NaN point
  cas.cloud()->positions()[3 * 16 + 5] = Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
  return cas;
}

TEST(SceneCodec, CloudsOfTheirDepthImageAreStoredAsReferencesAndRebuiltExactly) {
  const Cas cas = RgbdFrame();
  const auto bson = EncodeScene(cas, {});
  const std::string json = BsonToJson(bson.data(), bson.size());
  EXPECT_NE(json.find("\"positions_from\" : \"depth\""), std::string::npos) << json.substr(0, 3000);
  EXPECT_NE(json.find("\"colors_from\" : \"color\""), std::string::npos);
  EXPECT_EQ(json.find("\"positions\" :"), std::string::npos);
  const DecodedScene decoded = DecodeScene(bson, Registry());
  const Cas& back = decoded.cas;
  const auto& c0 = *cas.cloud();
  const auto& c1 = *back.cloud();
  ASSERT_EQ(c1.size(), c0.size());
  EXPECT_EQ(std::memcmp(c0.positions().data(), c1.positions().data(), c0.size() * 12), 0);
  EXPECT_TRUE(std::isnan(c1.positions()[3 * 16 + 5].z()));
  EXPECT_FLOAT_EQ(c1.positions()[2 * 16 + 3].x(), static_cast<float>((3 - 7.5) * 1.113 / 13.125));
  EXPECT_EQ(c1.colors(), c0.colors());
  EXPECT_EQ(EncodeScene(back, decoded.info), bson);

  // One point changed by an annotator: no longer its depth image's, stored whole.
  Cas edited = RgbdFrame();
  edited.cloud()->positions()[7].x() += 0.001f;
  edited.cloud()->colors()[9][0] ^= 1;
  const auto raw = EncodeScene(edited, {});
  EXPECT_GT(raw.size(), bson.size() + 192u * 15);
  const Cas raw_back = DecodeScene(raw, Registry()).cas;
  EXPECT_EQ(std::memcmp(edited.cloud()->positions().data(), raw_back.cloud()->positions().data(), c0.size() * 12), 0);
  EXPECT_EQ(raw_back.cloud()->colors(), edited.cloud()->colors());
}

TEST(SceneCodec, ACloudReferenceWithoutItsDepthImageIsNamed) {
  Cas cas = RgbdFrame();
  auto bson = EncodeScene(cas, {});
  // Rename the depth view so that the reference points at nothing.
  const std::string key("depth");
  const std::string doc(bson.begin(), bson.end());
  const auto at = doc.find(std::string("\x03") + key + '\0');
  ASSERT_NE(at, std::string::npos);
  bson[at + 1] = 'D';
  try {
    DecodeScene(bson, Registry());
    FAIL() << "a cloud without its depth image decoded";
  } catch (const TypeError& e) {
    EXPECT_EQ(std::string(e.what()),
              "views.cloud.positions_from: depth, but the scene has no depth image and intrinsics");
  }
}

TEST(SceneCodec, PngImagesAreLossless) {
  Cas cas = FullFrame();
  SceneCodecOptions options;
  options.png_images = true;
  const auto bson = EncodeScene(cas, {}, options);
  const auto back = DecodeScene(bson, Registry()).cas;
  EXPECT_EQ(std::memcmp(cas.color()->data(), back.color()->data(), cas.color()->byte_size()), 0);
  EXPECT_EQ(std::memcmp(cas.depth()->data(), back.depth()->data(), cas.depth()->byte_size()), 0);
  EXPECT_NE(BsonToJson(bson.data(), bson.size()).find("\"encoding\" : \"png\""), std::string::npos);
}

// OpenCV decodes any format at the size it announces: a stored "png"
// image must be a PNG of the document's size (an imported dump is input).
TEST(SceneCodec, AStoredPngMustBeAPngOfTheDeclaredSize) {
  Cas cas = FullFrame();
  SceneCodecOptions options;
  options.png_images = true;
  const auto bson = EncodeScene(cas, {}, options);
  const std::string bytes(bson.begin(), bson.end());
  const std::size_t png = bytes.find("\x89PNG\r\n\x1a\n");
  ASSERT_NE(png, std::string::npos);
  const auto error_of = [&](std::vector<std::uint8_t> doc) {
    try {
      DecodeScene(doc, Registry());
    } catch (const TypeError& e) {
      return std::string(e.what());
    }
    return std::string("(decoded)");
  };
  auto other_format = bson;
  std::memcpy(other_format.data() + png, "\0\0\0\x0cjP  ", 8);  // a JPEG 2000 signature
  EXPECT_NE(error_of(other_format).find(".pixels: not a PNG of "), std::string::npos) << error_of(other_format);
  auto other_size = bson;
  other_size[png + 16] = 0x7f;  // IHDR width: 2 Gpixel wide
  EXPECT_NE(error_of(other_size).find(".pixels: not a PNG of "), std::string::npos) << error_of(other_size);
}

TEST(SceneCodec, UnknownTypesAreKeptAndWrittenBackUnchanged) {
  const auto with_plugins = test::RegistryWithTestPlugins();
  Cas cas = FullFrame();
  auto value = with_plugins->CreateType("example.PointCount");
  RandomFiller filler(3);
  value->Accept(filler);
  cas.Annotate(std::move(value), 0.5f);
  const auto bson = EncodeScene(cas, {});
  const Registry bare;  // no plugins: example.PointCount is unknown here
  DecodedScene decoded = DecodeScene(bson, bare);
  ASSERT_EQ(decoded.cas.scene_annotations().size(), 1u);
  const auto* opaque = dynamic_cast<const OpaqueFeatureStructure*>(decoded.cas.scene_annotations()[0].value.get());
  ASSERT_NE(opaque, nullptr);
  EXPECT_EQ(opaque->type_name(), "example.PointCount");
  EXPECT_EQ(EncodeScene(decoded.cas, decoded.info), bson);
  // ... and decodes into the real type where the plugin is loaded.
  const auto full = DecodeScene(EncodeScene(decoded.cas, decoded.info), *with_plugins).cas;
  EXPECT_EQ(FeaturesToJson(*full.scene_annotations()[0].value), FeaturesToJson(*cas.scene_annotations()[0].value));
}

TEST(SceneCodec, LargeArraysAreBinaryWithDtypeShapeAndByteOrder) {
  Cas cas = FullFrame();
  const auto bson = EncodeScene(cas, {});
  const std::string json = BsonToJson(bson.data(), bson.size());
  EXPECT_NE(json.find("\"positions\" : { \"dtype\" : \"float32\", \"shape\" : [ 192, 3 ], \"byte_order\" : "
                      "\"little\", \"encoding\" : \"raw\", \"data\" : { \"$binary\""),
            std::string::npos)
      << json.substr(0, 2000);
}

// An annotation whose array was left empty (a ColorLabels without its
// histogram) used to be stored and then refused on every read: "0 bytes,
// but float32 with this shape needs 4".
TEST(SceneCodec, EmptyArraysReadBackEmpty) {
  ColorLabels labels;
  labels.colors = {ColorName::kRed};
  labels.ratios = {1.0f};
  ASSERT_EQ(labels.hsv_histogram.element_count(), 0u);
  const auto bson = EncodeFeatures(labels);
  ColorLabels back;
  back.hsv_histogram = NumericArray::FromVector(std::vector<float>{1, 2}, {2});
  DecodeFeatures(bson.data(), bson.size(), back);
  EXPECT_EQ(back.hsv_histogram.element_count(), 0u);
  EXPECT_TRUE(back.hsv_histogram.shape().empty());
  EXPECT_EQ(back.colors, labels.colors);
}

TEST(SceneCodec, MalformedFeaturesAreNamed) {
  Plane plane;
  auto bson = EncodeFeatures(plane);
  Plane back;
  DecodeFeatures(bson.data(), bson.size(), back);
  // A document of another shape: the message names the feature.
  const auto other = EncodeFeatures(*test::RegistryWithTestPlugins()->CreateType("percas.ColorLabels"));
  try {
    DecodeFeatures(other.data(), other.size(), back);
    FAIL() << "decoded a ColorLabels document as a Plane";
  } catch (const TypeError& e) {
    EXPECT_EQ(std::string(e.what()), "percas.Plane.coefficients: missing");
  }
}

// Every truncation and many single-byte corruptions of a real scene document
// give a TypeError (or decode to something), never a crash or an overread
// (this test runs under AddressSanitizer in scripts/test.sh's sanitizer mode).
TEST(SceneCodec, TruncatedAndCorruptedDocumentsAreClearErrors) {
  const auto registry = test::RegistryWithTestPlugins();
  Cas cas = FullFrame();
  Hypothesis& h = cas.AddHypothesis({0, 1, 2}, Roi{0, 0, 1, 1});
  Plane plane;
  plane.hull = {{0, 0, 1}, {1, 0, 1}, {0, 1, 1}};
  cas.Annotate(h, plane);
  const auto bson = EncodeScene(cas, {});
  int errors = 0;
  for (std::size_t size = 0; size < bson.size(); size += 1 + size / 50) {
    std::vector<std::uint8_t> truncated(bson.begin(), bson.begin() + static_cast<std::ptrdiff_t>(size));
    try {
      DecodeScene(truncated, *registry);
      ADD_FAILURE() << "a " << size << "-byte prefix decoded";
    } catch (const TypeError& e) {
      ++errors;
      EXPECT_NE(std::string(e.what()).find("scene document"), std::string::npos) << e.what();
    }
  }
  EXPECT_GT(errors, 50);
  std::mt19937 rng(5);
  int decoded = 0, rejected = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    std::vector<std::uint8_t> corrupt = bson;
    const std::size_t at = rng() % corrupt.size();
    corrupt[at] = static_cast<std::uint8_t>(rng());
    try {
      DecodeScene(corrupt, *registry);
      ++decoded;  // e.g. a changed pixel value: still a valid scene
    } catch (const TypeError&) {
      ++rejected;
    }
  }
  EXPECT_GT(rejected, 100);
  EXPECT_GT(decoded, 100);
  // A foreign document.
  const auto other = EncodeFeatures(plane);
  try {
    DecodeScene(other, *registry);
    FAIL();
  } catch (const TypeError& e) {
    EXPECT_EQ(std::string(e.what()), "format: missing");
  }
}

}  // namespace
}  // namespace percas
