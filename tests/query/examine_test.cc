// `examine`: an attribute the live pipeline did not compute is computed
// from the stored scene of the object's last sighting, written back, and
// found by the next detect; without stored data the answer is a plan.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "percas/memory/perceptual_memory.h"
#include "query/random_objects.h"
#include "support/test_support.h"

namespace percas {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

Eigen::Vector3d Position(const json& p) { return {p[0].get<double>(), p[1].get<double>(), p[2].get<double>()}; }

TEST(ExamineCli, ComputesAMissingAttributeFromTheStoredSceneAndRemembersIt) {
  const std::string dir = test::TempDir("examine_cli");
  auto r = test::RunTool("percas", {"synth", "--sequence", "--out", dir + "/seq", "--frames", "6", "--event-every", "3",
                                    "--width", "320", "--height", "240", "--seed", "11", "--min-objects", "4", "--max-objects", "6"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // The live pipeline without its colour step: objects are remembered
  // with shapes and boxes but no colours.
  std::ofstream(dir + "/no_color.yaml") << "extends: tabletop\nname: no_color\nsteps:\n  - name: color\n    remove: true\n";
  const std::string memory = "sqlite:" + dir + "/memory.db";
  r = test::RunTool("percas", {"run", dir + "/no_color.yaml", "--input", dir + "/seq/pcd", "--memory", memory, "-q",
                               "-o", dir + "/out.jsonl"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::vector<std::string> truths;
  for (const auto& e : fs::directory_iterator(dir + "/seq/truth")) truths.push_back(e.path().string());
  std::sort(truths.begin(), truths.end());
  const json truth = json::parse(test::ReadTextFile(truths.back()));

  r = test::RunTool("percas", {"query", memory, R"({"detect": {"state": "present"}})"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json present = json::parse(r.out);
  ASSERT_GE(present["objects"].size(), 2u);
  // Every remembered object examined for its colour; where a true object
  // stands at its place, the colour is checked against the truth.
  int examined = 0, judged = 0, right = 0;
  for (const auto& o : present["objects"]) {
    EXPECT_FALSE(o.contains("color")) << "the pipeline has no colour step: " << o.dump();
    const std::string id = o["identity"].get<std::string>();
    r = test::RunTool("percas", {"query", memory, json{{"examine", {{"object", id}, {"attributes", {"color"}}}}}.dump()});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const json answer = json::parse(r.out);
    ++examined;
    EXPECT_TRUE(answer["from_memory"].get<bool>()) << answer.dump();
    EXPECT_EQ(answer["objects"][0]["identity"], id);
    // Only the colour step ran: the stored scene had hypotheses and boxes.
    ASSERT_EQ(answer["plan"].size(), 1u) << answer.dump();
    EXPECT_EQ(answer["plan"][0]["annotator"], "ColorAnnotator");
    const json& found = answer["found"]["color"];
    ASSERT_TRUE(found.is_array() && !found.empty()) << answer.dump();
    for (const auto& t : truth["objects"]) {
      if (t["visible_points"].get<int>() < 300) continue;
      if ((Position(o["pose"]["position"]) - Position(t["pose_world"]["position"])).norm() > 0.05) continue;
      ++judged;
      right += std::find(found.begin(), found.end(), t["color"]) != found.end();
    }
    // Remembered: the next detect by that colour finds the object.
    r = test::RunTool("percas", {"query", memory, json{{"detect", {{"color", found[0]}}}}.dump()});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const json detected = json::parse(r.out);
    bool seen = false;
    for (const auto& d : detected["objects"]) seen |= d["identity"] == id;
    EXPECT_TRUE(seen) << id << " not found by its examined colour " << found[0] << ": " << r.out;
  }
  ASSERT_GE(examined, 2);
  ASSERT_GE(judged, 2);
  std::printf("examine color from stored scenes: %d objects, %d/%d given their true colour\n", examined, right, judged);
  EXPECT_GE(right, judged - 1);  // the colour step on the same points as a live run: one miss allowed

  r = test::RunTool("percas", {"query", memory, R"({"examine": {"object": "obj-none", "attributes": ["color"]}})"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("examine: no remembered object 'obj-none'"), std::string::npos) << r.err;
  r = test::RunTool("percas", {"query", memory, R"({"examine": {"object": "x", "attributes": ["logo"]}})"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("unknown attribute 'logo' (known: color,"), std::string::npos) << r.err;
  r = test::RunTool("percas", {"query", memory, R"({"examine": {"object": "x"}})"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("examine: no attributes given"), std::string::npos) << r.err;
}

TEST(ExamineCli, WithoutAStoredSceneAnswersThePlanALiveFrameNeeds) {
  const std::string dir = test::TempDir("examine_plan");
  const auto objects = test::RandomObjects(5, 3);
  {
    auto memory = OpenMemory(dir + "/memory.db");
    memory->PutObjects(objects);
  }
  auto r = test::RunTool("percas", {"query", "sqlite:" + dir + "/memory.db",
                                    json{{"examine", {{"object", objects[2].id}, {"attributes", {"color"}}}}}.dump()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json answer = json::parse(r.out);
  EXPECT_FALSE(answer["from_memory"].get<bool>());
  EXPECT_NE(answer["reason"].get<std::string>().find("no stored scene holds " + objects[2].id), std::string::npos);
  // The live plan: segmentation first, the colour step last.
  ASSERT_GE(answer["plan"].size(), 3u);
  EXPECT_EQ(answer["plan"].back()["annotator"], "ColorAnnotator");
  EXPECT_EQ(answer["objects"][0]["identity"], objects[2].id);
  EXPECT_TRUE(answer["found"].empty());
}

}  // namespace
}  // namespace percas
