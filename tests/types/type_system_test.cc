#include <gtest/gtest.h>

#include <cmath>

#include "percas/error.h"
#include "percas/registry.h"
#include "percas/types/feature_json.h"
#include "percas/types/type_catalogue.h"

namespace percas {
namespace {

enum class Mood { kCalm, kBusy };
PERCAS_ENUM_NAMES(Mood, "calm", "busy")

struct Leaf {
  std::string label = "leaf";
  Eigen::Vector2f uv = Eigen::Vector2f::Zero();
  void Serialize(FeatureVisitor& v) {
    v("label", label);
    v("uv", uv);
  }
};

// Every feature kind the type system supports, once.
struct Everything : FeatureStructureOf<Everything> {
  static constexpr std::string_view kTypeName = "test.Everything";
  static constexpr int kTypeVersion = 3;
  static constexpr std::string_view kTypeDoc = "All feature kinds.";

  bool flag = false;
  std::int32_t small = 0;
  std::int64_t big = 0;
  std::uint8_t byte = 0;
  float ratio = 0;
  double precise = 0;
  std::string name;
  Mood mood = Mood::kCalm;
  Eigen::Vector3f position = Eigen::Vector3f::Zero();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Zero();
  std::vector<double> values;
  std::vector<std::string> words;
  std::vector<Eigen::Vector3f> points;
  std::vector<Mood> moods;
  std::vector<bool> flags;
  NumericArray descriptors;
  Leaf leaf;
  std::vector<Leaf> leaves;
  FsRef other;

  void Serialize(FeatureVisitor& v) {
    v("flag", flag, "a bool");
    v("small", small);
    v("big", big);
    v("byte", byte);
    v("ratio", ratio);
    v("precise", precise);
    v("name", name);
    v("mood", mood);
    v("position", position);
    v("rotation", rotation);
    v("values", values);
    v("words", words);
    v("points", points);
    v("moods", moods);
    v("flags", flags);
    v("descriptors", descriptors);
    v("leaf", leaf);
    v("leaves", leaves);
    v("other", other);
  }
};

struct DuplicateFeature : FeatureStructureOf<DuplicateFeature> {
  static constexpr std::string_view kTypeName = "test.DuplicateFeature";
  static constexpr int kTypeVersion = 1;
  static constexpr std::string_view kTypeDoc = "Broken.";
  int a = 0, b = 0;
  void Serialize(FeatureVisitor& v) {
    v("a", a);
    v("a", b);
  }
};

struct BadName : FeatureStructureOf<BadName> {
  static constexpr std::string_view kTypeName = "NoNamespace";
  static constexpr int kTypeVersion = 1;
  static constexpr std::string_view kTypeDoc = "Broken.";
  void Serialize(FeatureVisitor&) {}
};

Everything MakeFilled() {
  Everything e;
  e.flag = true;
  e.small = -123456;
  e.big = 9007199254740993LL;  // not representable as a double: must survive exactly
  e.byte = 250;
  e.ratio = 0.25f;
  e.precise = 1.0 / 3.0;
  e.name = "mug \"blue\"";
  e.mood = Mood::kBusy;
  e.position = Eigen::Vector3f(1.5f, -2.f, 3.25f);
  e.rotation << 1, 2, 3, 4, 5, 6, 7, 8, 9;
  e.values = {0.5, -1.5};
  e.words = {"a", "bc"};
  e.points = {Eigen::Vector3f(1, 2, 3), Eigen::Vector3f(4, 5, 6)};
  e.moods = {Mood::kBusy, Mood::kCalm};
  e.flags = {true, false, true};
  e.descriptors = NumericArray::FromVector<std::uint8_t>({1, 2, 3, 4, 5, 6}, {2, 3});
  e.leaf.label = "root";
  e.leaf.uv = Eigen::Vector2f(0.5f, 0.75f);
  e.leaves.resize(2);
  e.leaves[1].label = "second";
  e.other = FsRef{42};
  return e;
}

TEST(TypeSystem, JsonRoundTripKeepsEveryFeatureKind) {
  Everything in = MakeFilled();
  const std::string json = FeaturesToJson(in);
  Everything out;
  FeaturesFromJson(json, out);
  EXPECT_EQ(out.flag, true);
  EXPECT_EQ(out.small, -123456);
  EXPECT_EQ(out.big, 9007199254740993LL);
  EXPECT_EQ(out.byte, 250);
  EXPECT_FLOAT_EQ(out.ratio, 0.25f);
  EXPECT_DOUBLE_EQ(out.precise, 1.0 / 3.0);
  EXPECT_EQ(out.name, "mug \"blue\"");
  EXPECT_EQ(out.mood, Mood::kBusy);
  EXPECT_EQ(out.position, in.position);
  EXPECT_EQ(out.rotation, in.rotation);
  EXPECT_EQ(out.rotation(0, 2), 3.0);  // row-major in JSON, column-major in Eigen
  EXPECT_EQ(out.values, in.values);
  EXPECT_EQ(out.words, in.words);
  ASSERT_EQ(out.points.size(), 2u);
  EXPECT_EQ(out.points[1], Eigen::Vector3f(4, 5, 6));
  EXPECT_EQ(out.moods, in.moods);
  EXPECT_EQ(out.flags, in.flags);
  EXPECT_EQ(out.descriptors, in.descriptors);
  EXPECT_EQ(out.descriptors.shape(), (std::vector<std::int64_t>{2, 3}));
  EXPECT_EQ(out.leaf.label, "root");
  EXPECT_EQ(out.leaf.uv, in.leaf.uv);
  ASSERT_EQ(out.leaves.size(), 2u);
  EXPECT_EQ(out.leaves[1].label, "second");
  EXPECT_EQ(out.other, FsRef{42});
  // And the JSON itself is in the documented shape.
  EXPECT_NE(json.find("\"mood\":\"busy\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"rotation\":[[1.0,2.0,3.0],[4.0,5.0,6.0],[7.0,8.0,9.0]]"), std::string::npos)
      << json;
  EXPECT_NE(json.find("\"descriptors\":{\"dtype\":\"uint8\",\"shape\":[2,3],\"data\":[1,2,3,4,5,6]}"),
            std::string::npos)
      << json;
}

TEST(TypeSystem, NonFiniteFloatsBecomeNullAndComeBackAsNaN) {
  Everything in;
  in.ratio = std::numeric_limits<float>::quiet_NaN();
  const std::string json = FeaturesToJson(in);
  EXPECT_NE(json.find("\"ratio\":null"), std::string::npos);
  Everything out;
  FeaturesFromJson(json, out);
  EXPECT_TRUE(std::isnan(out.ratio));
}

void ExpectReadError(const std::string& mutate_from, const std::string& mutate_to,
                     const std::string& expected_message) {
  Everything in = MakeFilled();
  std::string json = FeaturesToJson(in);
  const auto at = json.find(mutate_from);
  ASSERT_NE(at, std::string::npos) << mutate_from << " not in " << json;
  json.replace(at, mutate_from.size(), mutate_to);
  Everything out;
  try {
    FeaturesFromJson(json, out);
    FAIL() << "no error for " << mutate_to;
  } catch (const TypeError& e) {
    EXPECT_NE(std::string(e.what()).find(expected_message), std::string::npos)
        << e.what() << " (wanted: " << expected_message << ")";
  }
}

TEST(TypeSystem, ReadingRejectsValuesOutsideTheDeclaration) {
  ExpectReadError("\"mood\":\"busy\"", "\"mood\":\"mauve\"",
                  "test.Everything.mood: 'mauve' is not one of calm, busy");
  ExpectReadError("\"byte\":250", "\"byte\":300", "test.Everything.byte: 300 is out of range");
  ExpectReadError("\"small\":-123456", "\"small\":1.5", "test.Everything.small: expected an integer");
  ExpectReadError("\"position\":[1.5,-2.0,3.25]", "\"position\":[1.5,-2.0]",
                  "test.Everything.position: expected a 3x1 matrix");
  ExpectReadError("\"flag\":true,", "", "test.Everything.flag: missing");
  ExpectReadError("\"label\":\"second\"", "\"label\":7", "test.Everything.leaves[1].label: expected a string");
  ExpectReadError("\"shape\":[2,3]", "\"shape\":[2,4]", "test.Everything.descriptors: NumericArray: 6 bytes given but dtype uint8 and the shape need 8");
}

// A stored type that gained a feature in its second version: documents
// written by the first lack it.
struct LampV1 : FeatureStructureOf<LampV1> {
  static constexpr std::string_view kTypeName = "test.Lamp";
  static constexpr int kTypeVersion = 1;
  static constexpr std::string_view kTypeDoc = "A lamp, as first declared.";
  double watts = 0;
  void Serialize(FeatureVisitor& v) { v("watts", watts, "power"); }
};
struct Lamp : FeatureStructureOf<Lamp> {
  static constexpr std::string_view kTypeName = "test.Lamp";
  static constexpr int kTypeVersion = 2;
  static constexpr std::string_view kTypeDoc = "A lamp.";
  double watts = 0;
  std::int64_t lumens = 800;
  void Serialize(FeatureVisitor& v) {
    v("watts", watts, "power");
    v.Added(2, "lumens", lumens, "light (800 in version 1 documents)");
  }
};

TEST(TypeSystem, AFeatureAddedInALaterVersionReadsBackAsConstructedFromOlderDocuments) {
  LampV1 old;
  old.watts = 60;
  Lamp lamp;
  FeaturesFromJson(FeaturesToJson(old), lamp);
  EXPECT_EQ(lamp.watts, 60);
  EXPECT_EQ(lamp.lumens, 800);
  lamp.lumens = 1500;
  Lamp again;
  const std::string json = FeaturesToJson(lamp);
  EXPECT_NE(json.find("\"lumens\":1500"), std::string::npos) << json;
  FeaturesFromJson(json, again);
  EXPECT_EQ(again.lumens, 1500);
  // Features there from the first are still required.
  EXPECT_THROW(FeaturesFromJson("{\"lumens\":1}", again), TypeError);
  // And an added feature that is there must be of its kind.
  EXPECT_THROW(FeaturesFromJson("{\"watts\":1,\"lumens\":\"bright\"}", again), TypeError);
  EXPECT_NE(DescribeType(MakeTypeInfo<Lamp>("test")).find("lumens: int64 (since version 2)  # light"), std::string::npos)
      << DescribeType(MakeTypeInfo<Lamp>("test"));
}

TEST(TypeSystem, DescribeListsFeaturesWithKindsAndDocs) {
  const auto text = DescribeType(MakeTypeInfo<Everything>("test"));
  EXPECT_NE(text.find("test.Everything v3  # All feature kinds."), std::string::npos) << text;
  EXPECT_NE(text.find("  flag: bool  # a bool\n"), std::string::npos) << text;
  EXPECT_NE(text.find("  mood: enum{calm|busy}\n"), std::string::npos) << text;
  EXPECT_NE(text.find("  rotation: matrix<float64,3x3>\n"), std::string::npos) << text;
  EXPECT_NE(text.find("  points: array<matrix<float32,3x1>>\n"), std::string::npos) << text;
  EXPECT_NE(text.find("  leaf: struct\n    label: string\n    uv: matrix<float32,2x1>\n  leaves: array<struct>\n    label: string\n    uv: matrix<float32,2x1>\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("  other: ref\n"), std::string::npos) << text;
}

TEST(TypeSystem, RegistryRejectsBrokenDeclarationsAndClashes) {
  Registry registry;
  EXPECT_THROW(
      {
        try {
          registry.AddType(MakeTypeInfo<DuplicateFeature>("here"));
        } catch (const TypeError& e) {
          EXPECT_NE(std::string(e.what()).find("feature 'a' is declared twice"), std::string::npos);
          throw;
        }
      },
      TypeError);
  EXPECT_THROW(registry.AddType(MakeTypeInfo<BadName>("here")), TypeError);
  registry.AddType(MakeTypeInfo<Everything>("first.so"));
  try {
    registry.AddType(MakeTypeInfo<Everything>("second.so"));
    FAIL();
  } catch (const PluginError& e) {
    EXPECT_STREQ(e.what(), "type 'test.Everything' is registered by both first.so and second.so");
  }
  ASSERT_NE(registry.FindType("percas.Plane"), nullptr);  // built-ins are always there
  EXPECT_EQ(registry.FindType("percas.Plane")->origin, "libpercas");
}

TEST(TypeSystem, NumericArrayChecksDtypeAndSize) {
  auto a = NumericArray::FromVector<float>({1, 2, 3, 4}, {2, 2});
  EXPECT_EQ(a.element_count(), 4u);
  EXPECT_EQ(a.data<float>()[3], 4.f);
  EXPECT_THROW(a.data<double>(), TypeError);
  EXPECT_THROW(NumericArray::FromVector<float>({1, 2, 3}, {2, 2}), TypeError);
}

}  // namespace
}  // namespace percas
