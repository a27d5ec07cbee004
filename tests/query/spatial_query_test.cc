// Spatial relations between remembered objects and the semantic map's
// expectations, answered from a real SQLite memory.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "percas/error.h"
#include "percas/memory/perceptual_memory.h"
#include "percas/query/expectations.h"
#include "percas/query/query.h"
#include "percas/query/spatial_relation.h"
#include "percas/world/semantic_map.h"
#include "query/random_objects.h"
#include "support/test_support.h"

namespace percas {
namespace {

ObjectPose World(Eigen::Vector3d position, Eigen::Vector3d extent) {
  ObjectPose p;
  p.frame = "world";
  p.position = position;
  p.extent = extent;
  return p;
}

TEST(SpatialRelations, OnNeedsTheBottomAtTheTopAndTheCentreOverTheFootprint) {
  // A box 0.2 m high on a 0.8 m table: its top at 0.9 m.
  const ObjectPose box = World({1, 0, 0.8}, {0.3, 0.2, 0.2});
  EXPECT_TRUE(spatial::On(World({1.05, 0.05, 0.95}, {0.08, 0.08, 0.1}),
                          box)); // bottom at 0.90
  EXPECT_TRUE(spatial::On(World({1, 0, 0.98}, {0.08, 0.08, 0.1}),
                          box)); // 3 cm above: within the gap
  EXPECT_FALSE(
      spatial::On(World({1, 0, 1.0}, {0.08, 0.08, 0.1}), box)); // 5 cm above
  EXPECT_FALSE(spatial::On(World({1, 0.2, 0.95}, {0.08, 0.08, 0.1}),
                           box)); // beside: 0.2 > 0.15
  EXPECT_FALSE(
      spatial::On(box, World({1.05, 0.05, 0.95},
                             {0.08, 0.08, 0.1}))); // not the other way round
  EXPECT_FALSE(
      spatial::On(World({1, 0, 0.95}, {0, 0, 0}), box)); // no extent: not known
  ObjectPose sensor = World({1, 0, 0.95}, {0.08, 0.08, 0.1});
  sensor.frame = "sensor";
  EXPECT_FALSE(spatial::On(sensor, box)); // another frame
  // In the sensor frame up is -y: a box whose top is at y = 0.1 holds a
  // cup centred 5 cm above it.
  ObjectPose sensor_box = World({0, 0.2, 1}, {0.3, 0.2, 0.2}),
             cup = World({0, 0.05, 1}, {0.08, 0.08, 0.1});
  sensor_box.frame = cup.frame = "sensor";
  EXPECT_TRUE(spatial::On(cup, sensor_box));
}

TEST(SpatialRelations, LeftAndRightAreSeenFromTheViewer) {
  const ObjectPose b = World({1, 0, 0.8}, {0.1, 0.1, 0.1});
  const Eigen::Vector3d robot(0, 0, 1.2);
  // Looking along +x with z up, +y is to the left.
  EXPECT_NEAR(spatial::LeftOffset(World({1, 0.25, 0.8}, {}), b, robot), 0.25,
              1e-12);
  EXPECT_NEAR(spatial::LeftOffset(World({1, -0.1, 0.8}, {}), b, robot), -0.1,
              1e-12);
  // From the other side of the table, left and right swap.
  EXPECT_NEAR(spatial::LeftOffset(World({1, 0.25, 0.8}, {}), b, {2, 0, 1.2}),
              -0.25, 1e-12);
  // Further along the line of sight is neither.
  EXPECT_NEAR(spatial::LeftOffset(World({1.4, 0, 0.8}, {}), b, robot), 0,
              1e-12);
  EXPECT_TRUE(spatial::LeftOf(World({1, 0.25, 0.8}, {}), b, robot));
  EXPECT_FALSE(spatial::LeftOf(World({1, 0.01, 0.8}, {}), b,
                               robot)); // within the margin
  EXPECT_FALSE(spatial::RightOf(World({1, 0.25, 0.8}, {}), b, robot));
  // Behind the viewer is not left of anything the viewer looks at.
  EXPECT_FALSE(spatial::LeftOf(World({-1, 2, 0.8}, {}), b, robot));
  // The sensor frame: camera x is to the right, y down, z ahead.
  ObjectPose sb = World({0, 0, 1}, {}), left = World({-0.2, 0, 1}, {});
  sb.frame = left.frame = "sensor";
  EXPECT_NEAR(spatial::LeftOffset(left, sb, Eigen::Vector3d::Zero()), 0.2,
              1e-12);
  EXPECT_NEAR(spatial::Distance(left, sb), 0.2, 1e-12);
  EXPECT_TRUE(spatial::NextTo(left, sb));
  EXPECT_FALSE(spatial::NextTo(left, World({0.31, 0, 1}, {}))); // another frame
}

// A box on the table with a cup on it, a can to its left and a bowl to its
// right as the robot at the origin sees them, and a plate on the shelf.
class SpatialQueries : public ::testing::Test {
protected:
  void SetUp() override {
    path_ = test::TempDir("spatial_query") + "/memory.db";
    auto memory = OpenMemory(path_);
    Put(*memory, "obj-box", World({1, 0, 0.9}, {0.3, 0.2, 0.2}), "box", "blue",
        "table");
    Put(*memory, "obj-cup", World({1.02, 0.03, 1.05}, {0.08, 0.08, 0.1}),
        "cylinder", "red", "table");
    Put(*memory, "obj-can", World({1, 0.22, 0.86}, {0.07, 0.07, 0.12}),
        "cylinder", "green", "table");
    Put(*memory, "obj-bowl", World({1.05, -0.24, 0.84}, {0.15, 0.15, 0.08}),
        "sphere", "white", "table");
    Put(*memory, "obj-plate", World({-1, 2, 1.51}, {0.2, 0.2, 0.02}), "box",
        "white", "shelf");
    map_ = ParseSemanticMap(R"(
regions:
  - {name: table, center: [1, 0, 0.6], size: [1.2, 0.8, 1.2]}
  - {name: shelf, center: [-1, 2, 1.5], size: [0.6, 0.3, 0.4]}
)",
                            "map.yaml");
  }

  static void Put(PerceptualMemory &memory, const std::string &id,
                  const ObjectPose &pose, const std::string &shape,
                  const std::string &color, const std::string &location) {
    StoredObject o;
    o.id = id;
    o.state = "present";
    o.first_seen_ns = 1;
    o.last_seen_ns = 2;
    o.pose = pose;
    for (const auto &[key, value] : {std::pair{"shape", shape},
                                     {"color", color},
                                     {"location", location}}) {
      ObjectAttribute a;
      a.key = key;
      a.value = value;
      o.attributes.push_back(a);
    }
    memory.PutObject(o);
  }

  std::set<std::string> Ids(const std::string &json_query) const {
    const auto memory = OpenMemory(path_, MemoryAccess::kReadOnly);
    const Query q = ParseJsonQuery(json_query);
    q.Validated(test::RandomObjectsCatalogue());
    std::set<std::string> ids;
    for (const auto &m : AnswerQuery(q, *memory, &map_).objects)
      ids.insert(m.id);
    return ids;
  }

  std::string ErrorOf(const std::string &json_query,
                      bool with_map = true) const {
    try {
      const auto memory = OpenMemory(path_, MemoryAccess::kReadOnly);
      AnswerQuery(ParseJsonQuery(json_query), *memory,
                  with_map ? &map_ : nullptr);
    } catch (const ConfigError &e) {
      return e.what();
    }
    return "no error";
  }

  std::string path_;
  SemanticMap map_;
};

using Set = std::set<std::string>;

TEST_F(SpatialQueries, RelationsPickAmongTheEvidencesMatches) {
  EXPECT_EQ(Ids(R"({"detect": {"on": "obj-box"}})"), Set{"obj-cup"});
  EXPECT_EQ(Ids(R"({"detect": {"next_to": "obj-box"}})"),
            (Set{"obj-cup", "obj-can", "obj-bowl"}));
  EXPECT_EQ(Ids(R"({"detect": {"next_to": "obj-box", "shape": "cylinder"}})"),
            (Set{"obj-cup", "obj-can"}));
  // From the robot at the origin: the can (0.22 m) and the cup (3 cm) are
  // left of the box, the bowl right of it.
  EXPECT_EQ(
      Ids(R"({"detect": {"left_of": {"object": "obj-box", "from": [0, 0, 1.2]}}})"),
      (Set{"obj-cup", "obj-can"}));
  EXPECT_EQ(
      Ids(R"({"detect": {"right_of": {"object": "obj-box", "from": [0, 0, 1.2]}}})"),
      Set{"obj-bowl"});
  // From across the table they swap.
  EXPECT_EQ(
      Ids(R"({"detect": {"right_of": {"object": "obj-box", "from": [2, 0, 1.2]}, "color": "green"}})"),
      Set{"obj-can"});
  EXPECT_EQ(Ids(R"({"detect": {"inside": "shelf"}})"), Set{"obj-plate"});
  EXPECT_EQ(Ids(R"({"detect": {"inside": "table", "color": "white"}})"),
            Set{"obj-bowl"});
  // "on" a name that is no object is where the object was seen.
  EXPECT_EQ(Ids(R"({"detect": {"on": "shelf"}})"), Set{"obj-plate"});
  // The limit applies to what the relations keep.
  EXPECT_EQ(Ids(R"({"detect": {"next_to": "obj-box", "limit": 1}})").size(),
            1u);
}

TEST_F(SpatialQueries, RelationErrorsNameTheObjectRegionOrWhatIsMissing) {
  EXPECT_EQ(ErrorOf(R"({"detect": {"next_to": "obj-none"}})"),
            "next_to: no remembered object 'obj-none'");
  EXPECT_EQ(
      ErrorOf(R"({"detect": {"inside": "garage"}})"),
      "inside: no region 'garage' in the semantic map (regions: table, shelf)");
  EXPECT_EQ(ErrorOf(R"({"detect": {"inside": "table"}})", false),
            "inside: needs a semantic map (--map FILE)");
  EXPECT_EQ(ErrorOf(R"({"detect": {"left_of": "obj-box"}})"),
            "left_of: objects in the world frame need the viewer's position "
            "({\"object\": ..., \"from\": [x, y, z]})");
  EXPECT_EQ(
      ErrorOf(
          R"({"detect": {"left_of": {"object": "obj-box", "from": [0, 0]}}})"),
      "query: detect.left_of.from: expected [x, y, z]");
  EXPECT_EQ(ErrorOf(R"({"detect": {"left_of": {"from": [0, 0, 1]}}})"),
            "query: detect.left_of.object: missing");
  EXPECT_EQ(ErrorOf(R"({"detect": {"next_to": 3}})"),
            "query: detect.next_to: expected an object's identity");
}

TEST_F(SpatialQueries, ExpectationsReportInPlaceMisplacedAndMissing) {
  const SemanticMap map = ParseSemanticMap(R"(
regions:
  - {name: table, center: [1, 0, 0.6], size: [1.2, 0.8, 1.2]}
  - {name: shelf, center: [-1, 2, 1.5], size: [0.6, 0.3, 0.4]}
expected:
  - {name: mug, region: table, where: {color: red, shape: cylinder}}
  - {name: plates, region: table, where: {color: white, shape: box}}
  - {name: ball, region: shelf, where: {shape: sphere, color: blue}}
)",
                                           "kitchen.yaml");
  const auto memory = OpenMemory(path_, MemoryAccess::kReadOnly);
  const auto report =
      CheckExpectations(map, *memory, test::RandomObjectsCatalogue());
  ASSERT_EQ(report.entries.size(), 3u);
  EXPECT_EQ(report.entries[0].status, ExpectationReport::Status::kInPlace);
  ASSERT_EQ(report.entries[0].objects.size(), 1u);
  EXPECT_EQ(report.entries[0].objects[0].id, "obj-cup");
  EXPECT_EQ(report.entries[1].status, ExpectationReport::Status::kMisplaced);
  ASSERT_EQ(report.entries[1].objects.size(), 1u);
  EXPECT_EQ(report.entries[1].objects[0].id, "obj-plate");
  EXPECT_EQ(report.entries[1].found_in, std::vector<std::string>{"shelf"});
  EXPECT_EQ(report.entries[2].status, ExpectationReport::Status::kMissing);
  EXPECT_TRUE(report.entries[2].objects.empty());
  // Only the shelf's.
  const auto shelf =
      CheckExpectations(map, *memory, test::RandomObjectsCatalogue(), "shelf");
  ASSERT_EQ(shelf.entries.size(), 1u);
  EXPECT_EQ(shelf.entries[0].name, "ball");

  const auto json = nlohmann::json::parse(
      ExpectationJson(report, test::RandomObjectsCatalogue(), 10));
  EXPECT_EQ(json["in_place"], 1);
  EXPECT_EQ(json["misplaced"], 1);
  EXPECT_EQ(json["missing"], 1);
  EXPECT_EQ(json["expectations"][1]["objects"][0]["found_in"], "shelf");

  // An attribute no annotator declares: named with the map's file and line.
  const SemanticMap bad = ParseSemanticMap(
      "regions:\n  - {name: table, center: [1, 0, 0.6], size: [1, 1, "
      "1]}\nexpected:\n  - {region: table, where: {logo: x}}\n",
      "kitchen.yaml");
  try {
    CheckExpectations(bad, *memory, test::RandomObjectsCatalogue());
    FAIL() << "no error";
  } catch (const ConfigError &e) {
    EXPECT_EQ(
        std::string(e.what()).rfind("kitchen.yaml:4:5: expected[0]: unknown "
                                    "attribute 'logo' (known: color,",
                                    0),
        0u)
        << e.what();
  }
}

TEST_F(SpatialQueries, TheCliAnswersRelationsAndExpectationsWithAMap) {
  const std::string dir = test::TempDir("spatial_query_cli");
  std::ofstream(dir + "/kitchen.yaml") << R"(regions:
  - {name: table, center: [1, 0, 0.6], size: [1.2, 0.8, 1.2]}
  - {name: shelf, center: [-1, 2, 1.5], size: [0.6, 0.3, 0.4]}
expected:
  - {name: mug, region: table, where: {color: red, shape: cylinder}}
  - {name: plates, region: table, where: {color: white, shape: box}}
)";
  auto r = test::RunTool("percas",
                         {"query", path_, R"({"detect": {"inside": "shelf"}})",
                          "--map", dir + "/kitchen.yaml"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto answer = nlohmann::json::parse(r.out);
  ASSERT_EQ(answer["objects"].size(), 1u);
  EXPECT_EQ(answer["objects"][0]["identity"], "obj-plate");
  EXPECT_EQ(answer["objects"][0]["pose"]["extent"][0], 0.2);

  r = test::RunTool("percas", {"query", path_, R"({"expect": {}})", "--map",
                               dir + "/kitchen.yaml"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  answer = nlohmann::json::parse(r.out);
  EXPECT_EQ(answer["in_place"], 1);
  EXPECT_EQ(answer["misplaced"], 1);
  EXPECT_EQ(answer["expectations"][1]["status"], "misplaced");

  r = test::RunTool("percas", {"query", path_, R"({"expect": {}})"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("expect: needs the semantic map that expects the "
                       "objects (--map FILE)"),
            std::string::npos)
      << r.err;
  r = test::RunTool("percas",
                    {"query", path_, R"({"detect": {"inside": "table"}})",
                     "--map", dir + "/absent.yaml"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("absent.yaml: cannot open the semantic map"),
            std::string::npos)
      << r.err;
}

} // namespace
} // namespace percas
