#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "percas/engine.h"
#include "percas/error.h"
#include "percas/io/image_io.h"
#include "percas/frame_json.h"
#include "percas/typesystem/color_labels.h"
#include "percas/typesystem/object_identity.h"
#include "percas/typesystem/oriented_box.h"
#include "percas/typesystem/plane.h"
#include "percas/typesystem/shape_label.h"
#include "percas/typesystem/size_label.h"
#include "support/test_support.h"

namespace percas {
namespace {
using nlohmann::json;

Cas SceneWithTwoObjects() {
  Cas cas = test::MakeCas(test::MakePlaneCloud(6, 4, 1.f), 5, "frames/five.pcd");
  cas.set_stamp_ns(1234567890123LL);
  cas.set_producer("planes");
  Plane plane;
  plane.coefficients = Eigen::Vector4f(0, -1, 0, 0.5f);
  plane.inlier_count = 10;
  cas.Annotate(plane);
  const FsRef plane_ref = cas.LastAnnotationRef();

  cas.set_producer("objects");
  Hypothesis& mug = cas.AddHypothesis({0, 1, 6, 7}, Roi{0, 0, 2, 2});
  Hypothesis& box = cas.AddHypothesis({22, 23}, Roi{4, 3, 2, 1});
  OrientedBox obb;
  obb.centroid = Eigen::Vector3f(0.1f, 0.2f, 1.0f);
  obb.extent = Eigen::Vector3f(0.08f, 0.1f, 0.08f);
  obb.position = Eigen::Vector3f(0.1f, 0.25f, 1.0f);
  obb.supporting_plane = plane_ref;
  cas.Annotate(mug, obb, 0.9f);
  ColorLabels colors;
  colors.colors = {ColorName::kRed, ColorName::kWhite};
  colors.ratios = {0.7f, 0.3f};
  cas.Annotate(mug, colors);
  ShapeLabel shape;
  shape.shape = ShapeName::kCylinder;
  cas.Annotate(mug, shape, 0.8f);
  SizeLabel size;
  size.size = SizeName::kSmall;
  cas.Annotate(mug, size);
  ObjectIdentity identity;
  identity.object_id = "mug-1";
  cas.Annotate(mug, identity);
  (void)box;
  return cas;
}

TEST(FrameJson, MapsTypedAnnotationsToTheContractFields) {
  const Cas cas = SceneWithTwoObjects();
  FrameResult result;
  result.total_ms = 3.5;
  result.timings = {{"planes", 1.5}, {"objects", 2.0}};
  const json j = json::parse(FrameToJsonLine(cas, result));
  EXPECT_EQ(j["frame"], 5);
  EXPECT_EQ(j["source"], "frames/five.pcd");
  EXPECT_EQ(j["stamp_ns"], 1234567890123LL);
  EXPECT_EQ(j["timing_ms"]["total"], 3.5);
  EXPECT_EQ(j["timing_ms"]["objects"], 2.0);
  EXPECT_FALSE(j.contains("dropped"));
  EXPECT_FALSE(j.contains("failures"));
  ASSERT_EQ(j["planes"].size(), 1u);
  EXPECT_EQ(j["planes"][0]["annotator"], "planes");
  EXPECT_EQ(j["planes"][0]["features"]["coefficients"], json::array({0.0, -1.0, 0.0, 0.5}));
  EXPECT_EQ(j["annotations"], json::object());  // the plane is not repeated there

  ASSERT_EQ(j["objects"].size(), 2u);
  const json& mug = j["objects"][0];
  EXPECT_EQ(mug["id"], "h0");
  EXPECT_EQ(mug["points"], 4);
  EXPECT_EQ(mug["roi"], json::array({0, 0, 2, 2}));
  EXPECT_NEAR(mug["centroid"][1].get<double>(), 0.2, 1e-6);
  EXPECT_NEAR(mug["extent"][0].get<double>(), 0.08, 1e-6);
  EXPECT_NEAR(mug["pose"]["position"][1].get<double>(), 0.25, 1e-6);
  EXPECT_EQ(mug["pose"]["orientation"], json::array({0.0, 0.0, 0.0, 1.0}));
  EXPECT_EQ(mug["color"], json::array({"red", "white"}));
  EXPECT_EQ(mug["shape"], "cylinder");
  EXPECT_EQ(mug["size"], "small");
  EXPECT_EQ(mug["identity"], "mug-1");
  EXPECT_EQ(mug["annotations"]["percas.ShapeLabel"][0]["confidence"].get<double>(), 0.800000011920929);
  EXPECT_EQ(mug["annotations"]["percas.OrientedBox"][0]["features"]["supporting_plane"],
            j["planes"][0]["id"]);

  // Nothing produced for the second object: no invented fields.
  const json& box = j["objects"][1];
  EXPECT_EQ(box["id"], "h1");
  for (const char* absent : {"centroid", "extent", "pose", "color", "shape", "size"}) {
    EXPECT_FALSE(box.contains(absent)) << absent;
  }
  EXPECT_TRUE(box["identity"].is_null());
}

// percas render reads a finished run back: the same objects, points (from
// the mask), ROIs and annotations, so that the same line comes out again.
TEST(FrameJson, ALineRestoredWithItsMaskGivesTheSameLineAgain) {
  const Cas cas = SceneWithTwoObjects();
  FrameResult result;
  result.total_ms = 1;
  const std::string line = FrameToJsonLine(cas, result);
  const Image mask = ObjectMask(cas);
  Registry registry;
  Cas back = test::MakeCas(test::MakePlaneCloud(6, 4, 1.f), 5, "frames/five.pcd");
  back.set_stamp_ns(1234567890123LL);
  EXPECT_EQ(RestoreFrameJson(line, registry, &mask, back), 0u);
  ASSERT_EQ(back.hypotheses().size(), 2u);
  EXPECT_EQ(back.hypotheses()[0].indices(), cas.hypotheses()[0].indices());
  EXPECT_EQ(back.hypotheses()[1].roi(), cas.hypotheses()[1].roi());
  EXPECT_EQ(FrameToJsonLine(back, result), line);

  // Without the mask the objects have no points; a type no plugin registers is left out and counted.
  json doc = json::parse(line);
  doc["objects"][0]["annotations"]["acme.Unknown"] = json::array({{{"id", 99}, {"features", json::object()}}});
  Cas bare = test::MakeCas(test::MakePlaneCloud(6, 4, 1.f));
  EXPECT_EQ(RestoreFrameJson(doc.dump(), registry, nullptr, bare), 1u);
  EXPECT_TRUE(bare.hypotheses()[0].indices().empty());
  EXPECT_EQ(bare.hypotheses()[0].Find<ObjectIdentity>()->object_id, "mug-1");

  doc["objects"][0]["roi"] = "wide";
  Cas broken = test::MakeCas(test::MakePlaneCloud(6, 4, 1.f));
  try {
    RestoreFrameJson(doc.dump(), registry, nullptr, broken);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("objects[0].roi: expected [x, y, width, height]"), std::string::npos) << e.what();
  }
}

// Numbers a JSON line cannot hold in the CAS are errors naming the field
// (a fuzzer's roi of 4.4e71 was cast to int: undefined behaviour).
TEST(FrameJson, NumbersOutOfRangeAreErrorsNamingTheField) {
  const Cas cas = SceneWithTwoObjects();
  const json line = json::parse(FrameToJsonLine(cas, FrameResult{}));
  Registry registry;
  auto error_of = [&](const json& doc) {
    Cas back = test::MakeCas(test::MakePlaneCloud(6, 4, 1.f));
    try {
      RestoreFrameJson(doc.dump(), registry, nullptr, back);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  json doc = line;
  doc["objects"][1]["roi"][0] = 4.44444e+71;
  EXPECT_THAT(error_of(doc), ::testing::HasSubstr("objects[1].roi[0]: 4.44444e+71 is not an integer"));
  doc = line;
  doc["objects"][0]["roi"][2] = 2.5;
  EXPECT_THAT(error_of(doc), ::testing::HasSubstr("objects[0].roi[2]: 2.5 is not an integer"));
  doc = line;
  doc["objects"][0]["roi"][3] = -3000000000LL;
  EXPECT_THAT(error_of(doc), ::testing::HasSubstr("objects[0].roi[3]: -3000000000 is not an integer in [-2147483648, 2147483647]"));
  doc = line;
  doc["objects"][0]["roi"][1] = 7.0;  // a whole number written as a float is fine
  EXPECT_EQ(error_of(doc), "no error");
  doc = line;
  auto& identity = doc["objects"][0]["annotations"]["percas.ObjectIdentity"][0];
  ASSERT_TRUE(identity.is_object()) << doc["objects"][0].dump();
  identity["id"] = -1;
  EXPECT_THAT(error_of(doc), ::testing::HasSubstr(".id: -1 is not an integer in [0, "));
  identity["id"] = 3;
  identity["confidence"] = 1e300;
  EXPECT_THAT(error_of(doc), ::testing::HasSubstr(".confidence: 1e+300 is not a finite number"));
}

TEST(FrameJson, DroppedFramesAndFailuresAreReported) {
  const Cas cas = test::MakeCas(test::MakePlaneCloud(2, 2, 1.f));
  FrameResult result;
  result.dropped = true;
  result.dropped_by = "counter";
  result.drop_reason = "too few points";
  result.failures = {{"x", "step 'x' (X) failed"}};
  const json j = json::parse(FrameToJsonLine(cas, result));
  EXPECT_EQ(j["dropped"], (json{{"by", "counter"}, {"reason", "too few points"}}));
  EXPECT_EQ(j["failures"][0]["message"], "step 'x' (X) failed");
}

TEST(ObjectMask, KthObjectIsPixelValueK) {
  const Cas cas = SceneWithTwoObjects();
  const auto path = test::TempDir("mask") + "/five.png";
  WriteImage(path, ObjectMask(cas));  // as percas run --masks writes it
  const cv::Mat mask = cv::imread(path, cv::IMREAD_UNCHANGED);
  ASSERT_EQ(mask.type(), CV_16UC1);
  ASSERT_EQ(mask.cols, 6);
  ASSERT_EQ(mask.rows, 4);
  EXPECT_EQ(mask.at<std::uint16_t>(0, 0), 1);  // index 0
  EXPECT_EQ(mask.at<std::uint16_t>(1, 1), 1);  // index 7 = (u 1, v 1)
  EXPECT_EQ(mask.at<std::uint16_t>(3, 4), 2);  // index 22
  EXPECT_EQ(mask.at<std::uint16_t>(2, 2), 0);
  EXPECT_EQ(cv::countNonZero(mask), 6);
}

TEST(ObjectMask, FrameWithoutCloudIsAnError) {
  Cas cas;
  cas.set_source("img.png");
  EXPECT_THROW(ObjectMask(cas), Error);
}

}  // namespace
}  // namespace percas
