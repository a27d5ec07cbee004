// The semantic map: named regions and the objects expected in them.
#include "percas/world/semantic_map.h"

#include <gtest/gtest.h>

#include "percas/error.h"

namespace percas {
namespace {

std::string ErrorOf(const std::string &yaml) {
  try {
    ParseSemanticMap(yaml, "map.yaml");
  } catch (const ConfigError &e) {
    return e.what();
  }
  return "no error";
}

TEST(SemanticMap, SmallestContainingYawedRegionWins) {
  const SemanticMap map = ParseSemanticMap(R"(
regions:
  - name: kitchen
    center: [0, 0, 1]
    size: [10, 10, 2]
  - name: counter
    center: [2, 0, 1.1]
    size: [2, 0.6, 0.4]
    yaw: 1.5707963267948966
)",
                                           "map.yaml");
  ASSERT_EQ(map.regions.size(), 2u);
  // The counter is turned by 90°: 0.9 m along world y is inside, 0.9 m along x
  // is not.
  ASSERT_NE(map.Locate({2, 0.9, 1.0}), nullptr);
  EXPECT_EQ(map.Locate({2, 0.9, 1.0})->name, "counter");
  EXPECT_EQ(map.Locate({2.9, 0, 1.0})->name, "kitchen");
  EXPECT_EQ(map.Locate({2.32, 0, 1.0})->name, "kitchen");
  EXPECT_EQ(map.Locate({2.32, 0, 1.0}, 0.05)->name,
            "counter"); // within the margin
  EXPECT_EQ(map.Locate({20, 0, 1}), nullptr);
}

TEST(SemanticMap, ErrorsNameTheFileLineAndKey) {
  EXPECT_EQ(ErrorOf("regions:\n  - name: table\n    centre: [0, 0, 0]\n    "
                    "size: [1, 1, 1]\n"),
            "map.yaml:3:5: regions[0].centre: unknown key (expected one of: "
            "center, name, size, yaw)");
  EXPECT_EQ(ErrorOf("regions:\n  - name: table\n    center: [0, 0]\n    size: "
                    "[1, 1, 1]\n"),
            "map.yaml:3:13: regions[0].center: expected a list of three "
            "numbers [x, y, z]");
  EXPECT_EQ(ErrorOf("regions:\n  - name: table\n    center: [0, 0, 0]\n    "
                    "size: [1, -1, 1]\n"),
            "map.yaml:4:11: regions[0].size: every side must be positive");
  EXPECT_EQ(
      ErrorOf(
          "regions:\n  - name: t\n    center: [0, 0, 0]\n    size: [1, 1, 1]\n"
          "  - name: t\n    center: [1, 0, 0]\n    size: [1, 1, 1]\n"),
      "map.yaml:5:11: regions[1].name: 't' is used twice");
  EXPECT_EQ(ErrorOf("regions:\n  - name: table\n    size: [1, 1, 1]\n"),
            "map.yaml:2:5: regions[0].center: missing");
  // Found by fuzz/semantic_map_fuzz.cc: a list as a key was yaml-cpp's bare
  // "bad conversion".
  EXPECT_EQ(ErrorOf("regions:\n  - {name: t, center: [0, 0, 0], [1, 1, 1]}\n"),
            "map.yaml:2:34: regions[0].a key must be a name");
  EXPECT_EQ(
      ErrorOf("rooms: []\n"),
      "map.yaml:1:1: rooms: unknown key (expected one of: expected, regions)");
  EXPECT_THROW(LoadSemanticMap("/nonexistent/map.yaml"), IoError);
  EXPECT_EQ(ErrorOf("regions:\n  - name: table\n    center: [0, 0, 0]\n    "
                    "size: [1, 1, 1]\n    yaw: .nan\n"),
            "map.yaml:5:10: regions[0].yaw: '.nan' is not finite");
  EXPECT_EQ(
      ErrorOf(
          "regions:\n  - name:\n    center: [0, 0, 0]\n    size: [1, 1, 1]\n"),
      "map.yaml:2:5: regions[0].name: empty");
  EXPECT_EQ(ErrorOf("regions:\n  - name: a\n    name: b\n    center: [0, 0, "
                    "0]\n    size: [1, 1, 1]\n"),
            "map.yaml:3:5: regions[0].name: given twice");
}

constexpr const char *kRegions = "regions:\n  - name: table\n    center: [0, "
                                 "0, 0.4]\n    size: [1, 1, 0.8]\n";

TEST(SemanticMap, ExpectedObjectsNameTheirRegionAndAttributes) {
  const SemanticMap map = ParseSemanticMap(std::string(kRegions) + R"(expected:
  - name: ketchup
    region: table
    where: {shape: cylinder, color: red}
  - region: table
    where: {shape: box}
)",
                                           "map.yaml");
  ASSERT_EQ(map.expected.size(), 2u);
  EXPECT_EQ(map.expected[0].name, "ketchup");
  EXPECT_EQ(map.expected[0].region, "table");
  using Pairs = std::vector<std::pair<std::string, std::string>>;
  EXPECT_EQ(map.expected[0].where,
            (Pairs{{"shape", "cylinder"}, {"color", "red"}}));
  EXPECT_EQ(map.expected[0].origin, "map.yaml:6:5");
  EXPECT_EQ(map.expected[1].name,
            "expected[1]"); // no name: its place in the list
  ASSERT_NE(map.Find("table"), nullptr);
  EXPECT_EQ(map.Find("shelf"), nullptr);
}

TEST(SemanticMap, ExpectedObjectErrorsNameTheFileLineAndKey) {
  const std::string r = kRegions;
  EXPECT_EQ(
      ErrorOf(r + "expected:\n  - region: shelf\n    where: {shape: box}\n"),
      "map.yaml:6:13: expected[0].region: 'shelf' is no region of the map "
      "(regions: table)");
  EXPECT_EQ(ErrorOf(r + "expected:\n  - where: {shape: box}\n"),
            "map.yaml:6:5: expected[0].region: missing");
  EXPECT_EQ(
      ErrorOf(r + "expected:\n  - region: table\n    where: {}\n"),
      "map.yaml:7:12: expected[0].where: expected attribute: value pairs");
  EXPECT_EQ(
      ErrorOf(
          r +
          "expected:\n  - region: table\n    where: {color: [red, blue]}\n"),
      "map.yaml:7:20: expected[0].where.color: expected a name");
  EXPECT_EQ(
      ErrorOf(r + "expected:\n  - region: table\n    what: {color: red}\n"),
      "map.yaml:7:5: expected[0].what: unknown key (expected one of: name, "
      "region, where)");
  EXPECT_EQ(ErrorOf(r + "expected: {region: table}\n"),
            "map.yaml:5:11: expected: expected a list of objects");
}

} // namespace
} // namespace percas
