// The Prolog front end: remembered objects as facts, detect/2 against the
// reference matcher, user rules, spatial relations, and every Prolog error
// as a message (never a crash), through the library and `percas query`.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <thread>

#include "percas/annotator/services.h"
#include "percas/engine.h"
#include "percas/error.h"
#include "percas/io/frame_source.h"
#include "percas/memory/perceptual_memory.h"
#include "percas/pipeline/pipeline_loader.h"
#include "percas/query/expectations.h"
#include "percas/query/knowledge_base.h"
#include "percas/query/query.h"
#include "percas/registry.h"
#include "percas/world/semantic_map.h"
#include "query/random_objects.h"
#include "support/test_support.h"

namespace percas {
namespace {

using json = nlohmann::json;

std::string ErrorOf(const std::function<void()> &f) {
  try {
    f();
  } catch (const ConfigError &e) {
    return e.what();
  }
  return "";
}

std::set<std::string> IdSet(const std::vector<std::string> &ids) {
  return {ids.begin(), ids.end()};
}

std::set<std::string> IdSet(const ObjectQueryResult &r) {
  std::set<std::string> ids;
  for (const auto &m : r.objects)
    ids.insert(m.id);
  return ids;
}

// The objects one detect/2 goal binds to Objects.
std::vector<std::string> Detected(const KnowledgeBase &kb,
                                  const std::string &evidence) {
  const KnowledgeBaseAnswer a = kb.Ask("detect(" + evidence + ", Objects)");
  EXPECT_EQ(a.variables, std::vector<std::string>{"Objects"});
  EXPECT_EQ(a.solutions.size(), 1u);
  return a.objects;
}

class KnowledgeBaseTest : public ::testing::Test {
protected:
  void SetUp() override {
    if (!KnowledgeBase::Available())
      GTEST_SKIP() << "built without Prolog (PERCAS_WITH_PROLOG=OFF)";
  }
};

TEST_F(KnowledgeBaseTest, DetectGivesTheJsonFrontEndsAnswer) {
  const auto objects = test::RandomObjects(600, 21);
  KnowledgeBase kb(test::RandomObjectsCatalogue());
  for (const auto &o : objects)
    kb.Assert(o);
  EXPECT_EQ(kb.size(), 600u);
  // The same queries in both front ends: the same objects.
  const std::vector<std::pair<std::string, std::string>> pairs = {
      {"[color:red]", R"({"detect": {"color": "red"}})"},
      {"[color:red, shape:cylinder]",
       R"({"detect": {"color": "red", "shape": "cylinder"}})"},
      {"[shape:cylinder, color:red, location:table]",
       R"({"detect": {"color": "red", "shape": "cylinder", "location": "table"}})"},
      {"[color:blue, volume_l < 0.5, state:any]",
       R"({"detect": {"color": "blue", "volume_l": {"<": 0.5}, "state": "any"}})"},
      {"[shape:sphere, volume_l >= 1.5, volume_l < 1.8, state:gone]",
       R"({"detect": {"shape": "sphere", "volume_l": {">=": 1.5, "<": 1.8}, "state": "gone"}})"},
      {"[not(color:red), shape:box]",
       R"({"detect": {"color": {"!=": "red"}, "shape": "box"}})"},
      {"[state:occluded]", R"({"detect": {"state": "occluded"}})"},
      {"[state:occluded, state:gone, color:white]",
       R"({"detect": {"color": "white", "state": "any"}})"},
  };
  std::size_t answered = 0;
  for (const auto &[prolog, json_text] : pairs) {
    ObjectQuery q = ParseJsonQuery(json_text).detect();
    if (prolog.find("state:occluded, state:gone") != std::string::npos)
      q.states = {"occluded", "gone"};
    const ObjectQueryResult reference = MatchObjects(objects, q);
    const auto detected = Detected(kb, prolog);
    EXPECT_EQ(IdSet(detected), IdSet(reference)) << prolog;
    EXPECT_EQ(detected.size(), IdSet(detected).size())
        << prolog << ": an object named twice";
    answered += detected.size();
  }
  EXPECT_GT(answered, 300u); // the queries are not all empty
  // Only the first evidence's objects are examined, not the memory.
  const KnowledgeBaseAnswer two =
      kb.Ask("detect([color:red, shape:cylinder], Os)");
  const auto red_present = MatchObjects(
      objects, ParseJsonQuery(R"({"detect": {"color": "red"}})").detect());
  EXPECT_GE(two.examined, static_cast<std::int64_t>(two.objects.size()));
  EXPECT_LE(two.examined,
            static_cast<std::int64_t>(red_present.objects.size()) +
                60); // a second red counts twice
  EXPECT_LT(two.examined, 200);
}

TEST_F(KnowledgeBaseTest, FactsCarryStatePoseTimesAndConfidence) {
  auto objects = test::RandomObjects(3, 4);
  KnowledgeBase kb(test::RandomObjectsCatalogue());
  for (const auto &o : objects)
    kb.Assert(o);
  const StoredObject &o = objects[1];
  const std::string id = "'" + o.id + "'"; // obj-00001 unquoted is obj - 1
  auto a = kb.Ask("state(" + id + ", S), seen(" + id + ", T), pose(" + id +
                  ", F, [X, _, _], _)");
  ASSERT_EQ(a.solutions.size(), 1u);
  EXPECT_EQ(a.variables, (std::vector<std::string>{"S", "T", "F", "X"}));
  EXPECT_EQ(a.solutions[0][0], o.state);
  EXPECT_EQ(a.solutions[0][1], std::to_string(o.last_seen_ns));
  EXPECT_EQ(a.solutions[0][2], "world");
  EXPECT_NEAR(std::stod(a.solutions[0][3]), o.pose.position.x(), 1e-12);
  a = kb.Ask("confidence(" + id + ", shape, V, C)");
  const auto shape = std::find_if(o.attributes.begin(), o.attributes.end(),
                                  [](auto &x) { return x.key == "shape"; });
  ASSERT_NE(shape, o.attributes.end());
  ASSERT_EQ(a.solutions.size(), 1u);
  EXPECT_EQ(a.solutions[0][0], shape->value);
  EXPECT_NEAR(std::stod(a.solutions[0][1]), shape->confidence, 1e-6);
  // Assert replaces: the object's old shape is gone, not kept beside the new
  // one.
  objects[1].attributes.erase(objects[1].attributes.begin() +
                              (shape - o.attributes.begin()));
  kb.Assert(objects[1]);
  EXPECT_TRUE(kb.Ask("shape(" + id + ", V)").solutions.empty());
  EXPECT_EQ(kb.Ask("object(O)").solutions.size(), 3u);
  kb.Retract(objects[0].id);
  EXPECT_EQ(kb.size(), 2u);
  EXPECT_EQ(IdSet(kb.Ask("object(O)").objects),
            (std::set<std::string>{objects[1].id, objects[2].id}));
}

TEST_F(KnowledgeBaseTest, UserRulesDeriveCategoriesAndCoOccurrence) {
  const std::string dir = test::TempDir("kb_rules");
  std::ofstream(dir + "/kitchen.pl")
      << R"(% a red cylinder is a ketchup bottle; salt is a white small box
category(O, ketchup) :- shape(O, cylinder), color(O, red).
category(O, salt) :- shape(O, box), color(O, white).
% ketchup co-occurs with salt: expect salt next to a ketchup bottle
expect_salt_near(K) :- category(K, ketchup), \+ (next_to(K, S), category(S, salt)).
)";
  StoredObject ketchup, salt, lonely;
  ketchup.id = "obj-ketchup";
  salt.id = "obj-salt";
  lonely.id = "obj-lonely";
  for (StoredObject *o : {&ketchup, &salt, &lonely}) {
    o->state = "present";
    o->pose.frame = "world";
  }
  ketchup.pose.position = {1.0, 0.0, 0.8};
  salt.pose.position = {1.2, 0.0, 0.8};
  lonely.pose.position = {3.0, 0.0, 0.8};
  const auto attribute = [](StoredObject &o, std::string key,
                            std::string value) {
    ObjectAttribute a;
    a.key = std::move(key);
    a.value = std::move(value);
    o.attributes.push_back(a);
  };
  attribute(ketchup, "shape", "cylinder");
  attribute(ketchup, "color", "red");
  attribute(salt, "shape", "box");
  attribute(salt, "color", "white");
  attribute(lonely, "shape", "cylinder");
  attribute(lonely, "color", "red");
  KnowledgeBase kb(test::RandomObjectsCatalogue());
  kb.LoadRules(dir + "/kitchen.pl");
  for (const auto *o : {&ketchup, &salt, &lonely})
    kb.Assert(*o);
  EXPECT_EQ(IdSet(kb.Ask("category(O, ketchup)").objects),
            (std::set<std::string>{"obj-ketchup", "obj-lonely"}));
  EXPECT_EQ(kb.Ask("category(O, salt)").objects,
            std::vector<std::string>{"obj-salt"});
  EXPECT_EQ(kb.Ask("expect_salt_near(K)").objects,
            std::vector<std::string>{"obj-lonely"});
  // Spatial relations from the poses: 0.2 m apart is next to, 2 m is not.
  EXPECT_EQ(kb.Ask("next_to(obj-ketchup, B)").solutions.size(),
            0u); // obj-ketchup is not an atom: a - b
  // Only the bindings name objects: the goal's own atom is not an answer.
  EXPECT_EQ(kb.Ask("next_to('obj-ketchup', B)").objects,
            std::vector<std::string>{"obj-salt"});
  const auto d = kb.Ask("distance('obj-ketchup', 'obj-lonely', D)");
  ASSERT_EQ(d.solutions.size(), 1u);
  EXPECT_NEAR(std::stod(d.solutions[0][0]), 2.0, 1e-9);
  // A second knowledge base shares neither facts nor rules.
  KnowledgeBase other(test::RandomObjectsCatalogue());
  EXPECT_TRUE(other.Ask("object(O)").solutions.empty());
  EXPECT_EQ(
      ErrorOf([&] { other.Ask("category(O, ketchup)"); }),
      "Prolog: unknown predicate category/2 (no fact or rule defines it)");
}

TEST_F(KnowledgeBaseTest, PrologErrorsAreMessagesNamingTheProblem) {
  const std::string dir = test::TempDir("kb_errors");
  std::ofstream(dir + "/broken.pl") << "good(1).\nbad(X) :- X = .\n";
  KnowledgeBase kb(test::RandomObjectsCatalogue());
  EXPECT_EQ(ErrorOf([&] { kb.LoadRules(dir + "/broken.pl"); }),
            dir + "/broken.pl:2:14: Syntax error: Unbalanced operator");
  // Nothing of a file that does not read is added, not even its good clause.
  EXPECT_EQ(ErrorOf([&] { kb.Ask("good(X)"); }),
            "Prolog: unknown predicate good/1 (no fact or rule defines it)");
  EXPECT_EQ(ErrorOf([&] { kb.LoadRules(dir + "/missing.pl"); }),
            dir + "/missing.pl: cannot read the rule file");
  EXPECT_EQ(ErrorOf([&] { kb.Ask("detect([logo:x], Os)"); }),
            "Prolog: detect/2: unknown attribute 'logo' (known: color, "
            "location, shape, volume_l)");
  EXPECT_EQ(ErrorOf([&] { kb.Ask("detect([color:purple], Os)"); }),
            "Prolog: detect/2: color: unknown value 'purple' (one of red, "
            "green, blue, white)");
  EXPECT_EQ(
      ErrorOf([&] { kb.Ask("detect([state:lost], Os)"); }),
      "Prolog: detect/2: state lost (expected present, occluded, gone or any)");
  EXPECT_NE(ErrorOf([&] {
              kb.Ask("detect([color:red, Os)");
            }).find("Prolog: goal:1:"),
            std::string::npos);
  // A runaway rule ends at the inference budget instead of hanging or
  // exhausting memory; a deep recursion at the stack limit.
  kb.LoadRulesText(
      "loop(X) :- loop(X).\ndeep(N) :- M is N + 1, deep(M), true.\n",
      "runaway.pl");
  EXPECT_NE(ErrorOf([&] {
              kb.Ask("loop(1)", 10, 1'000'000);
            }).find("did not finish within 1,000,000 inferences"),
            std::string::npos);
  const std::string stack =
      ErrorOf([&] { kb.Ask("deep(0)", 10, 1'000'000'000); });
  EXPECT_NE(stack.find("Stack limit"), std::string::npos) << stack;
  EXPECT_NE(ErrorOf([&] { kb.Ask("X is 1 / 0"); }).find("zero_divisor"),
            std::string::npos);
  // The engine still answers after every one of them, from any thread.
  std::size_t solutions = 0;
  std::thread([&] {
    solutions = kb.Ask("member(X, [a, b, c])").solutions.size();
  }).join();
  EXPECT_EQ(solutions, 3u);
}

// Objects scattered over two tables, a third of them stacked on another, in
// a memory; the map's regions and expectations over them.
std::vector<StoredObject> ScatteredObjects(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> x(0.0, 2.0), y(-0.6, 0.6),
      side(0.05, 0.3);
  auto objects = test::RandomObjects(n, seed);
  for (int i = 0; i < n; ++i) {
    ObjectPose &p = objects[i].pose;
    p.extent = Eigen::Vector3d(side(rng), side(rng), side(rng));
    if (p.extent.x() < p.extent.y())
      std::swap(p.extent.x(), p.extent.y());
    p.position = Eigen::Vector3d(x(rng), y(rng), 0.8 + p.extent.z() / 2);
    if (i > 0 && rng() % 3 == 0) { // on an earlier one, a little off its centre
      const ObjectPose &below = objects[rng() % i].pose;
      p.position =
          below.position +
          Eigen::Vector3d(0.02, -0.01,
                          (below.extent.z() + p.extent.z()) / 2 + 0.01);
    }
    if (rng() % 10 == 0)
      p.frame = "sensor";
  }
  return objects;
}

TEST_F(KnowledgeBaseTest, SpatialRelationsAndExpectationsGiveTheCppAnswers) {
  const auto objects = ScatteredObjects(120, 5);
  const std::string path = test::TempDir("kb_spatial") + "/memory.db";
  {
    auto memory = OpenMemory(path);
    memory->PutObjects(objects);
  }
  const auto memory = OpenMemory(path, MemoryAccess::kReadOnly);
  const SemanticMap map = ParseSemanticMap(R"(
regions:
  - {name: left_table, center: [0.5, 0, 0.6], size: [1, 1.2, 1.2], yaw: 0.3}
  - {name: right_table, center: [1.5, 0, 0.6], size: [1, 1.2, 1.2]}
expected:
  - {name: red_box, region: left_table, where: {color: red, shape: box}}
  - {name: blue_sphere, region: right_table, where: {color: blue, shape: sphere}}
  - {name: white_cylinder, region: left_table, where: {color: white, shape: cylinder}}
  - {name: green_box, region: right_table, where: {color: green, shape: box, location: shelf}}
)",
                                           "map.yaml");
  KnowledgeBase kb(test::RandomObjectsCatalogue());
  kb.Sync(*memory);
  kb.AssertMap(map);
  const auto cpp = [&](const Query &q) {
    return IdSet(AnswerQuery(q, *memory, &map));
  };
  const auto prolog = [&](const std::string &goal) {
    return IdSet(kb.Ask(goal).objects);
  };
  int on = 0, beside = 0, inside = 0;
  for (int t = 0; t < 20; ++t) {
    const std::string &b = objects[static_cast<std::size_t>(t * 5)].id;
    // L: the only binding, so the answer's objects are the relation's.
    const auto ask = [&](const std::string &relation) {
      return prolog("findall(O, (object(O), " + relation + "), L)");
    };
    const auto all = [](Query q) { return q.InState("any"); };
    const auto on_b = cpp(all(Query::Detect().On(b)));
    EXPECT_EQ(ask("on(O, '" + b + "')"), on_b) << b;
    EXPECT_EQ(ask("next_to(O, '" + b + "')"),
              cpp(all(Query::Detect().NextTo(b))))
        << b;
    const Eigen::Vector3d robot(-0.5, 0.2, 1.3);
    const auto left = cpp(all(Query::Detect().LeftOf(b, robot)));
    EXPECT_EQ(ask("left_of(O, '" + b + "', [-0.5, 0.2, 1.3])"), left) << b;
    EXPECT_EQ(ask("right_of(O, '" + b + "', [-0.5, 0.2, 1.3])"),
              cpp(all(Query::Detect().RightOf(b, robot))))
        << b;
    on += static_cast<int>(on_b.size());
    beside += static_cast<int>(left.size());
  }
  for (const char *region : {"left_table", "right_table"}) {
    const auto in = cpp(Query::Detect().InState("any").Inside(region));
    EXPECT_EQ(prolog(std::string("findall(O, (object(O), inside(O, ") + region +
                     ")), L)"),
              in);
    inside += static_cast<int>(in.size());
  }
  // Enough of each for the comparison to mean something.
  EXPECT_GE(on, 5);
  EXPECT_GE(beside, 40);
  EXPECT_GE(inside, 80);

  const ExpectationReport report =
      CheckExpectations(map, *memory, test::RandomObjectsCatalogue());
  std::set<std::string> statuses;
  for (const auto &e : report.entries) {
    statuses.insert(StatusName(e.status));
    std::set<std::string> ids;
    for (const auto &m : e.objects)
      ids.insert(m.id);
    const std::string name = e.name;
    switch (e.status) {
    case ExpectationReport::Status::kInPlace:
      EXPECT_EQ(prolog("in_place(" + name + ", O)"), ids) << name;
      EXPECT_TRUE(kb.Ask("misplaced(" + name + ", _)").solutions.empty())
          << name;
      break;
    case ExpectationReport::Status::kMisplaced:
      EXPECT_EQ(prolog("misplaced(" + name + ", O)"), ids) << name;
      break;
    case ExpectationReport::Status::kMissing:
      EXPECT_EQ(kb.Ask("missing(" + name + ")").solutions.size(), 1u) << name;
      break;
    }
    if (e.status != ExpectationReport::Status::kMissing) {
      EXPECT_TRUE(kb.Ask("missing(" + name + ")").solutions.empty()) << name;
    }
  }
  EXPECT_GE(statuses.size(),
            2u); // the map's four expectations do not all end alike
}

// An executive's run: the tabletop pipeline over a generated sequence with
// the knowledge base following the identity step's writes. After every
// frame its facts are the memory's.
TEST_F(KnowledgeBaseTest, FollowsTheMemoryFrameByFrameDuringARun) {
  const std::string dir = test::TempDir("kb_follow");
  const auto r =
      test::RunTool("percas", {"synth", "--sequence", "--out", dir + "/seq",
                               "--frames", "8", "--event-every", "2", "--width",
                               "320", "--height", "240", "--seed", "13"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  Registry registry;
  registry.LoadPlugins({test::BinaryDir() + "/lib/percas/plugins"});
  const PipelineConfig config =
      LoadPipeline(test::SourceDir() + "/pipelines/tabletop.yaml", registry);
  auto memory = OpenMemory("sqlite:" + dir + "/memory.db");
  KnowledgeBase kb(AttributeCatalogue::FromRegistry(registry));
  Services services;
  services.memory = memory.get();
  services.put_object = kb.Following(*memory);
  Engine engine(config, registry, services);
  const auto source = OpenFrameSource(config.source, {dir + "/seq/pcd"});
  // The facts as text, and the memory's objects the same way.
  const auto facts = [&](const KnowledgeBase &k) {
    const auto a = k.Ask(
        "findall(O-S-T, (object(O), state(O, S), seen(O, T)), L), msort(L, M)");
    return a.solutions.empty() ? std::string() : a.solutions.front().back();
  };
  int frames = 0, compared = 0;
  std::string last;
  RunPipeline(
      engine, *source, RunOptions{},
      [&](const Cas &, const FrameResult &) {
        ++frames;
        KnowledgeBase fresh(AttributeCatalogue::FromRegistry(registry));
        fresh.Sync(*memory);
        EXPECT_EQ(kb.size(), fresh.size()) << "frame " << frames;
        last = facts(kb);
        EXPECT_EQ(last, facts(fresh)) << "frame " << frames;
        compared += !last.empty() && last != "[]";
      },
      [](std::size_t, const std::string &message) {
        ADD_FAILURE() << message;
      });
  engine.Close();
  EXPECT_EQ(frames, 8);
  EXPECT_GE(compared, 7); // objects from the first frame or second on
  EXPECT_GE(kb.size(), 3u);
  // The attributes came with the beliefs: colour facts answer.
  EXPECT_FALSE(kb.Ask("findall(O, color(O, _), L)").objects.empty());
}

TEST_F(KnowledgeBaseTest, SyncReplacesTheFactsWithTheMemorysObjects) {
  const std::string dir = test::TempDir("kb_sync");
  auto memory = OpenMemory(dir + "/memory.db");
  const auto objects = test::RandomObjects(40, 3);
  memory->PutObjects({objects.begin(), objects.begin() + 30});
  KnowledgeBase kb(test::RandomObjectsCatalogue());
  kb.Assert(objects[35]); // not in the memory: Sync drops it
  kb.Sync(*memory);
  EXPECT_EQ(kb.size(), 30u);
  EXPECT_EQ(kb.Ask("object(O)").objects.size(), 30u);
  const auto q =
      ParseJsonQuery(R"({"detect": {"color": "green", "state": "any"}})")
          .detect();
  EXPECT_EQ(IdSet(Detected(kb, "[color:green, state:any]")),
            IdSet(memory->FindObjects(q)));
}

TEST_F(KnowledgeBaseTest, TheCliAnswersAPrologGoalWithRulesFromAMemory) {
  const std::string dir = test::TempDir("kb_cli");
  const auto objects = test::RandomObjects(200, 17);
  {
    auto memory = OpenMemory(dir + "/memory.db");
    memory->PutObjects(objects);
  }
  std::ofstream(dir + "/rules.pl") << "ketchup(O) :- shape(O, cylinder), "
                                      "color(O, red), state(O, present).\n";
  const std::string memory = "sqlite:" + dir + "/memory.db";
  auto r =
      test::RunTool("percas", {"query", memory,
                               "detect([color:red, shape:cylinder], Objects)"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json prolog = json::parse(r.out);
  r = test::RunTool("percas",
                    {"query", memory,
                     R"({"detect": {"color": "red", "shape": "cylinder"}})"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json plain = json::parse(r.out);
  std::set<std::string> a, b;
  for (const auto &o : prolog["objects"])
    a.insert(o["identity"].get<std::string>());
  for (const auto &o : plain["objects"])
    b.insert(o["identity"].get<std::string>());
  EXPECT_FALSE(a.empty());
  EXPECT_EQ(a, b);
  EXPECT_EQ(prolog["bindings"].size(), 1u);
  EXPECT_EQ(prolog["objects"][0]["shape"], "cylinder");
  EXPECT_TRUE(prolog["objects"][0].contains("provenance"));
  r = test::RunTool(
      "percas", {"query", memory, "ketchup(O)", "--rules", dir + "/rules.pl"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json derived = json::parse(r.out);
  std::set<std::string> c;
  for (const auto &o : derived["objects"])
    c.insert(o["identity"].get<std::string>());
  EXPECT_EQ(c, a); // the rule is the same description
  // One solution per proof: an object with two red colours proves it twice.
  EXPECT_GE(derived["bindings"].size(), a.size());

  std::ofstream(dir + "/bad.pl") << "ketchup(O) :- shape(O, cylinder\n";
  r = test::RunTool(
      "percas", {"query", memory, "ketchup(O)", "--rules", dir + "/bad.pl"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(dir + "/bad.pl:"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  r = test::RunTool("percas", {"query", memory, "logo(O, x)"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("unknown predicate logo/2"), std::string::npos) << r.err;
  r = test::RunTool("percas",
                    {"query", memory, R"({"detect": {"color": "red"}})",
                     "--rules", dir + "/rules.pl"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--rules applies to Prolog goals"), std::string::npos)
      << r.err;
}

} // namespace
} // namespace percas
