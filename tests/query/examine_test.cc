// `examine`: an attribute the live pipeline did not compute is computed
// from the stored scene of the object's last sighting, written back, and
// found by the next detect; without stored data the answer is a plan.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "percas/memory/perceptual_memory.h"
#include "query/random_objects.h"
#include "support/test_support.h"

namespace percas {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

Eigen::Vector3d Position(const json &p) {
  return {p[0].get<double>(), p[1].get<double>(), p[2].get<double>()};
}

TEST(ExamineCli, ComputesAMissingAttributeFromTheStoredSceneAndRemembersIt) {
  const std::string dir = test::TempDir("examine_cli");
  auto r = test::RunTool(
      "percas", {"synth", "--sequence", "--out", dir + "/seq", "--frames", "6",
                 "--event-every", "3", "--width", "320", "--height", "240",
                 "--seed", "11", "--min-objects", "4", "--max-objects", "6"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // The live pipeline without its colour step: objects are remembered
  // with shapes and boxes but no colours.
  std::ofstream(dir + "/no_color.yaml")
      << "extends: tabletop\nname: no_color\nsteps:\n  - name: color\n    "
         "remove: true\n";
  const std::string memory = "sqlite:" + dir + "/memory.db";
  r = test::RunTool("percas",
                    {"run", dir + "/no_color.yaml", "--input", dir + "/seq/pcd",
                     "--memory", memory, "-q", "-o", dir + "/out.jsonl"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::vector<std::string> truths;
  for (const auto &e : fs::directory_iterator(dir + "/seq/truth"))
    truths.push_back(e.path().string());
  std::sort(truths.begin(), truths.end());
  const json truth = json::parse(test::ReadTextFile(truths.back()));

  r = test::RunTool("percas",
                    {"query", memory, R"({"detect": {"state": "present"}})"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json present = json::parse(r.out);
  ASSERT_GE(present["objects"].size(), 2u);
  // Every remembered object examined for its colour; where a true object
  // stands at its place, the colour is checked against the truth.
  int examined = 0, judged = 0, right = 0;
  for (const auto &o : present["objects"]) {
    EXPECT_FALSE(o.contains("color"))
        << "the pipeline has no colour step: " << o.dump();
    const std::string id = o["identity"].get<std::string>();
    r = test::RunTool(
        "percas",
        {"query", memory,
         json{{"examine", {{"object", id}, {"attributes", {"color"}}}}}
             .dump()});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const json answer = json::parse(r.out);
    ++examined;
    EXPECT_TRUE(answer["from_memory"].get<bool>()) << answer.dump();
    EXPECT_EQ(answer["objects"][0]["identity"], id);
    // Only the colour step ran: the stored scene had hypotheses and boxes.
    ASSERT_EQ(answer["plan"].size(), 1u) << answer.dump();
    EXPECT_EQ(answer["plan"][0]["annotator"], "ColorAnnotator");
    const json &found = answer["found"]["color"];
    ASSERT_TRUE(found.is_array() && !found.empty()) << answer.dump();
    for (const auto &t : truth["objects"]) {
      if (t["visible_points"].get<int>() < 300)
        continue;
      if ((Position(o["pose"]["position"]) -
           Position(t["pose_world"]["position"]))
              .norm() > 0.05)
        continue;
      ++judged;
      right += std::find(found.begin(), found.end(), t["color"]) != found.end();
    }
    // Remembered: the next detect by that colour finds the object.
    r = test::RunTool(
        "percas",
        {"query", memory, json{{"detect", {{"color", found[0]}}}}.dump()});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const json detected = json::parse(r.out);
    bool seen = false;
    for (const auto &d : detected["objects"])
      seen |= d["identity"] == id;
    EXPECT_TRUE(seen) << id << " not found by its examined colour " << found[0]
                      << ": " << r.out;
  }
  ASSERT_GE(examined, 2);
  ASSERT_GE(judged, 2);
  std::printf("examine color from stored scenes: %d objects, %d/%d given their "
              "true colour\n",
              examined, right, judged);
  EXPECT_GE(right, judged - 1); // the colour step on the same points as a live
                                // run: one miss allowed

  r = test::RunTool(
      "percas",
      {"query", memory,
       R"({"examine": {"object": "obj-none", "attributes": ["color"]}})"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("examine: no remembered object 'obj-none'"),
            std::string::npos)
      << r.err;
  r = test::RunTool(
      "percas", {"query", memory,
                 R"({"examine": {"object": "x", "attributes": ["logo"]}})"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("unknown attribute 'logo' (known: color,"),
            std::string::npos)
      << r.err;
  r = test::RunTool("percas",
                    {"query", memory, R"({"examine": {"object": "x"}})"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("examine: no attributes given"), std::string::npos)
      << r.err;
}

// PSORR run by examine on an object's stored scene gives the model and the
// pose the live recognition pipeline gives on that frame.
TEST(ExamineCli, AModelAndItsPoseFromTheStoredSceneAreTheLivePipelines) {
  const std::string dir = test::TempDir("examine_pose");
  auto r = test::RunTool("percas", {"synth", "--workpieces", "-n", "3",
                                    "--seed", "1000", "-o", dir});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string library = dir + "/lib.psorr";
  for (const char *name : {"l_bracket", "flanged_shaft", "boss_block"}) {
    r = test::RunTool("percas", {"model", "add", library, name,
                                 dir + "/models/" + name + ".obj"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  // Remembered without recognition: boxes and identities only.
  std::ofstream(dir + "/remember.yaml")
      << "extends: recognition\nname: remember\nsteps:\n  - name: psorr\n"
         "    remove: true\n  - annotator: GeometryAnnotator\n"
         "  - annotator: IdentityResolution\n";
  const std::string memory = "sqlite:" + dir + "/memory.db";
  r = test::RunTool("percas", {"run", dir + "/remember.yaml", "--input",
                               dir + "/pcd", "--memory", memory, "-q", "-o",
                               dir + "/remembered.jsonl"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::RunTool("percas",
                    {"run", test::SourceDir() + "/pipelines/recognition.yaml",
                     "--set", "psorr.library=" + library, "--input",
                     dir + "/pcd", "-q", "-o", dir + "/live.jsonl"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // The live recognitions by frame index.
  std::map<std::int64_t, std::vector<json>> live;
  {
    std::istringstream lines(test::ReadTextFile(dir + "/live.jsonl"));
    std::string line;
    while (std::getline(lines, line)) {
      const json frame = json::parse(line);
      for (const auto &o : frame["objects"]) {
        if (o.contains("recognition"))
          live[frame["frame"].get<std::int64_t>()].push_back(o["recognition"]);
      }
    }
  }
  r = test::RunTool("percas",
                    {"query", memory, R"({"detect": {"state": "any"}})"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json remembered = json::parse(r.out);
  int examined = 0, recognised = 0, same = 0;
  double worst_mm = 0, worst_deg = 0;
  for (const auto &o : remembered["objects"]) {
    EXPECT_FALSE(o.contains("model")) << o.dump();
    const std::string id = o["identity"].get<std::string>();
    const json query = {
        {"examine",
         {{"object", id},
          {"attributes", {"model", "model_position", "model_orientation"}}}}};
    r = test::RunTool("percas", {"query", memory, query.dump(), "--set",
                                 "PsorrAnnotator.library=" + library});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const json answer = json::parse(r.out);
    ++examined;
    ASSERT_TRUE(answer["from_memory"].get<bool>()) << answer.dump();
    // Hypotheses were stored, normals are not (the memory's default views):
    // they are estimated again, then PSORR runs.
    ASSERT_EQ(answer["plan"].size(), 2u) << answer.dump();
    EXPECT_EQ(answer["plan"][0]["annotator"], "NormalEstimator");
    EXPECT_EQ(answer["plan"][1]["annotator"], "PsorrAnnotator");
    const json &found = answer["found"];
    if (!found.contains("model"))
      continue;
    ++recognised;
    ASSERT_EQ(found["model_position"].size(), 3u) << answer.dump();
    ASSERT_EQ(found["model_orientation"].size(), 4u) << answer.dump();
    const json &object = answer["objects"][0];
    const std::int64_t frame =
        object["provenance"]["model_position"][0]["frame_index"]
            .get<std::int64_t>();
    const Eigen::Vector3d at = Position(found["model_position"]);
    const Eigen::Quaterniond q(found["model_orientation"][3].get<double>(),
                               found["model_orientation"][0].get<double>(),
                               found["model_orientation"][1].get<double>(),
                               found["model_orientation"][2].get<double>());
    // The live recognition of that frame nearest to it, of the same model.
    double best = 1e9;
    const json *match = nullptr;
    for (const auto &rec : live[frame]) {
      const double d = (Position(rec["pose"]["position"]) - at).norm();
      if (rec["model"] == found["model"][0] && d < best) {
        best = d;
        match = &rec;
      }
    }
    ASSERT_NE(match, nullptr)
        << "no live " << found["model"][0] << " in frame " << frame;
    const auto &lq = (*match)["pose"]["orientation"];
    const Eigen::Quaterniond live_q(lq[3].get<double>(), lq[0].get<double>(),
                                    lq[1].get<double>(), lq[2].get<double>());
    const double deg = live_q.angularDistance(q) * 180 / M_PI;
    worst_mm = std::max(worst_mm, best * 1000);
    worst_deg = std::max(worst_deg, deg);
    same += best < 1e-3 && deg < 0.1;
    // Remembered: the next detect by the model finds the object.
    r = test::RunTool(
        "percas",
        {"query", memory,
         json{{"detect", {{"model", found["model"][0]}, {"state", "any"}}}}
             .dump()});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find(id), std::string::npos) << r.out;
  }
  std::printf("examine model and pose: %d objects, %d recognised, %d at the "
              "live pose (worst %.3f mm, %.3f deg)\n",
              examined, recognised, same, worst_mm, worst_deg);
  ASSERT_GE(recognised, 3); // the live pipeline recognises 5 of the 6 instances
  EXPECT_EQ(same, recognised);

  // Without the library the planned step cannot open: the error names it,
  // and nothing is written.
  r = test::RunTool("percas",
                    {"query", memory,
                     json{{"examine",
                           {{"object", remembered["objects"][0]["identity"]},
                            {"attributes", {"model"}}}}}
                         .dump()});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("step 'PsorrAnnotator' (PsorrAnnotator) failed to open: "
                       "parameter library: no model library given"),
            std::string::npos)
      << r.err;
  r = test::RunTool("percas",
                    {"query", memory,
                     json{{"examine",
                           {{"object", remembered["objects"][0]["identity"]},
                            {"attributes", {"model"}}}}}
                         .dump(),
                     "--set", "Nope.library=x"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("Nope"), std::string::npos) << r.err;
}

TEST(ExamineCli, WithoutAStoredSceneAnswersThePlanALiveFrameNeeds) {
  const std::string dir = test::TempDir("examine_plan");
  const auto objects = test::RandomObjects(5, 3);
  {
    auto memory = OpenMemory(dir + "/memory.db");
    memory->PutObjects(objects);
  }
  auto r = test::RunTool(
      "percas",
      {"query", "sqlite:" + dir + "/memory.db",
       json{{"examine", {{"object", objects[2].id}, {"attributes", {"color"}}}}}
           .dump()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json answer = json::parse(r.out);
  EXPECT_FALSE(answer["from_memory"].get<bool>());
  EXPECT_NE(answer["reason"].get<std::string>().find("no stored scene holds " +
                                                     objects[2].id),
            std::string::npos);
  // The live plan: segmentation first, the colour step last.
  ASSERT_GE(answer["plan"].size(), 3u);
  EXPECT_EQ(answer["plan"].back()["annotator"], "ColorAnnotator");
  EXPECT_EQ(answer["objects"][0]["identity"], objects[2].id);
  EXPECT_TRUE(answer["found"].empty());
}

} // namespace
} // namespace percas
