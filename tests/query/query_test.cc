// Queries answered from memory: the JSON front end, the attribute
// catalogue, attributes read from annotations, and the SQLite store's
// pushed-down answers against the reference scan.
#include <bson/bson.h>
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>
#include <set>

#include "percas/cas/cas.h"
#include "percas/error.h"
#include "percas/memory/perceptual_memory.h"
#include "percas/pipeline/pipeline_loader.h"
#include "percas/query/query.h"
#include "percas/query/query_plan.h"
#include "percas/registry.h"
#include "percas/typesystem/builtin_types.h"
#include "percas/typesystem/color_labels.h"
#include "percas/typesystem/size_label.h"
#include "query/random_objects.h"
#include "support/test_support.h"

namespace percas {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using test::RandomObjects;

std::string ErrorOf(const std::function<void()> &f) {
  try {
    f();
  } catch (const ConfigError &e) {
    return e.what();
  }
  return "";
}

TEST(JsonQuery, EvidencesStatesTimesAndNumbersBecomeConstraints) {
  const Query q = ParseJsonQuery(
      R"({"detect": {"color": "red", "shape": "cylinder", "volume_l": {"<": 0.5, ">=": 0.1},
          "state": "any", "seen_after": 1000, "match": "partial", "limit": 3}})");
  const ObjectQuery &d = q.detect();
  ASSERT_EQ(d.where.size(), 4u);
  EXPECT_EQ(d.where[0].key, "color");
  EXPECT_EQ(d.where[0].value, "red");
  EXPECT_EQ(d.where[2].key, "volume_l");
  EXPECT_EQ(d.where[2].op, AttributeConstraint::Op::kLt);
  EXPECT_DOUBLE_EQ(d.where[2].number, 0.5);
  EXPECT_EQ(d.where[3].op, AttributeConstraint::Op::kGe);
  EXPECT_TRUE(d.states.empty());
  EXPECT_EQ(d.seen_after_ns, 1000);
  EXPECT_TRUE(d.partial);
  EXPECT_EQ(d.limit, 3u);
  EXPECT_NO_THROW(q.Validated(test::RandomObjectsCatalogue()));
  // The default state is present.
  EXPECT_EQ(ParseJsonQuery(R"({"detect": {"color": "red"}})").detect().states,
            std::vector<std::string>{"present"});
}

TEST(JsonQuery,
     UnknownKeysValuesAndMalformedQueriesAreOneLineErrorsNamingThem) {
  const auto catalogue = test::RandomObjectsCatalogue();
  const auto validate = [&](const std::string &text) {
    return ErrorOf([&] { ParseJsonQuery(text).Validated(catalogue); });
  };
  EXPECT_EQ(
      validate(R"({"detect": {"logo": "x"}})"),
      "unknown attribute 'logo' (known: color, location, shape, volume_l)");
  EXPECT_EQ(validate(R"({"detect": {"color": "purple"}})"),
            "color: unknown value 'purple' (one of red, green, blue, white)");
  EXPECT_EQ(validate(R"({"detect": {"volume_l": "big"}})"),
            "volume_l: a number attribute; compare it with a number (e.g. "
            "{\"<\": 0.5})");
  EXPECT_NE(validate(R"({"detect": {"color": "red")").find("query: not JSON"),
            std::string::npos);
  EXPECT_EQ(validate(R"({"examine": {"object": "x"}})"),
            "query: 'examine' (expected detect)");
  EXPECT_EQ(validate(R"({"detect": {"state": "lost"}})"),
            "state: 'lost' (expected present, occluded, gone or any)");
  EXPECT_EQ(validate(R"({"detect": {"volume_l": {"~": 1}}})"),
            "volume_l: operator '~' (expected =, !=, <, <=, > or >=)");
  EXPECT_EQ(validate(std::string(1000000, '[')),
            "query: nested deeper than 32 levels");
  EXPECT_EQ(
      validate(
          R"({"detect": {"location": "[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[["}})"),
      "");
  // An open domain (region names) takes any value.
  EXPECT_EQ(validate(R"({"detect": {"location": "kitchen_counter"}})"), "");
}

TEST(AttributeCatalogue, ComesFromTheAnnotatorsDeclarationsWithTheirDomains) {
  const auto registry = test::RegistryWithTestPlugins();
  const auto catalogue = AttributeCatalogue::FromRegistry(*registry);
  const auto *color = catalogue.Find("color");
  ASSERT_NE(color, nullptr) << catalogue.KeyList();
  EXPECT_EQ(color->annotator, "ColorAnnotator");
  EXPECT_TRUE(color->list);
  EXPECT_NE(std::find(color->values.begin(), color->values.end(), "red"),
            color->values.end());
  const auto *volume = catalogue.Find("volume_l");
  ASSERT_NE(volume, nullptr);
  EXPECT_TRUE(volume->numeric);
  const auto *shape = catalogue.Find("shape");
  ASSERT_NE(shape, nullptr);
  EXPECT_FALSE(shape->list);
  EXPECT_NE(std::find(shape->values.begin(), shape->values.end(), "cylinder"),
            shape->values.end());
  EXPECT_NE(catalogue.Find("location"), nullptr);
  EXPECT_NE(catalogue.Find("model"), nullptr);
}

TEST(QueryPlan, ClosesOverTheContractsAndIsADescriptorThatValidates) {
  // The shipped plugins only: the framework's test plugins write normals too.
  auto registry = std::make_unique<Registry>();
  registry->LoadPlugins({test::BinaryDir() + "/lib/percas/plugins"});
  const auto catalogue = AttributeCatalogue::FromRegistry(*registry);
  const std::string text =
      R"({"detect": {"color": "red", "shape": "cylinder"}})";
  const QueryPlan plan = PlanQuery(ParseJsonQuery(text), catalogue, *registry);
  std::vector<std::string> names;
  for (const auto &s : plan.steps)
    names.push_back(s.annotator);
  const auto at = [&](const std::string &n) {
    return std::find(names.begin(), names.end(), n) - names.begin();
  };
  for (const char *needed :
       {"ColorAnnotator", "ShapeAnnotator", "IdentityResolution",
        "ClusterExtractor", "PlaneAnnotator", "NormalEstimator"}) {
    EXPECT_LT(at(needed), static_cast<long>(names.size()))
        << needed << " missing from the plan";
  }
  EXPECT_EQ(names.back(), "IdentityResolution");
  EXPECT_LT(at("NormalEstimator"), at("PlaneAnnotator"));
  EXPECT_LT(at("PlaneAnnotator"), at("ClusterExtractor"));
  EXPECT_LT(at("ClusterExtractor"), at("ColorAnnotator"));
  // Nothing twice, nothing the query does not need (no recognition, no
  // descriptors).
  EXPECT_EQ(std::set<std::string>(names.begin(), names.end()).size(),
            names.size());
  EXPECT_EQ(at("PsorrAnnotator"), static_cast<long>(names.size()));
  EXPECT_EQ(at("GlobalFeatureAnnotator"), static_cast<long>(names.size()));
  // The printed plan is a descriptor the loader accepts: every read is produced
  // before it.
  EXPECT_NO_THROW(ParsePipeline(PlanDescriptor(plan, text, SourceKind::kPcd),
                                "plan.yaml", *registry));
  // Deterministic.
  const QueryPlan again = PlanQuery(ParseJsonQuery(text), catalogue, *registry);
  ASSERT_EQ(again.steps.size(), plan.steps.size());
  for (std::size_t k = 0; k < plan.steps.size(); ++k)
    EXPECT_EQ(again.steps[k].annotator, plan.steps[k].annotator);
  EXPECT_THROW(PlanQuery(ParseJsonQuery(R"({"detect": {"logo": "x"}})"),
                         catalogue, *registry),
               ConfigError);
}

// An annotator known by its declaration only (never run): what planning
// reads.
AnnotatorFactory Declared(const std::string &name,
                          std::vector<std::string> reads,
                          std::vector<std::string> writes,
                          const std::string &attribute = "") {
  AnnotatorFactory f;
  f.description.name = name;
  f.description.origin = "query_test";
  f.description.contract.reads_types = std::move(reads);
  f.description.contract.writes_types = std::move(writes);
  if (!attribute.empty()) {
    f.description.contract.attributes.push_back(
        {attribute, f.description.contract.writes_types.front() + ".value",
         false, "for the planner"});
  }
  f.create = [](const ParamValues &, std::string *error) {
    *error = "declared only";
    return std::unique_ptr<AnnotatorInstance>();
  };
  return f;
}

std::vector<std::string> Steps(const QueryPlan &plan) {
  std::vector<std::string> names;
  for (const auto &s : plan.steps)
    names.push_back(s.annotator);
  return names;
}

std::string PlanError(const Registry &registry, const std::string &key) {
  try {
    PlanAttributes({key}, AttributeCatalogue::FromRegistry(registry), registry,
                   PlanInputs{});
  } catch (const ConfigError &e) {
    return e.what();
  }
  return "no error";
}

TEST(QueryPlan, NamesTheOutputNoAnnotatorWritesAndTheCycle) {
  Registry registry;
  registry.AddAnnotator(
      Declared("LogoReader", {"test.Logo"}, {"test.LogoLabel"}, "logo"));
  EXPECT_EQ(PlanError(registry, "logo"),
            "no annotator outputs test.Logo, which LogoReader reads");
  registry.AddAnnotator(Declared("Ping", {"test.Pong"}, {"test.Ping"}));
  registry.AddAnnotator(Declared("Pong", {"test.Ping"}, {"test.Pong"}));
  registry.AddAnnotator(
      Declared("Echo", {"test.Ping"}, {"test.EchoLabel"}, "echo"));
  EXPECT_EQ(PlanError(registry, "echo"),
            "the annotators' contracts form a cycle: Echo needs Ping needs "
            "Pong needs Ping");
  EXPECT_EQ(PlanError(registry, "nothing"),
            "unknown attribute 'nothing' (known: echo, logo)");
}

TEST(QueryPlan, MeasuredCostsChooseAmongProducers) {
  Registry registry;
  registry.AddAnnotator(
      Declared("Labeller", {"test.Mark"}, {"test.MarkLabel"}, "mark"));
  registry.AddAnnotator(Declared("SlowMarker", {}, {"test.Mark"}));
  registry.AddAnnotator(Declared("FastMarker", {}, {"test.Mark"}));
  registry.AddAnnotator(Declared("TwoStepMarker", {"test.Pre"}, {"test.Mark"}));
  registry.AddAnnotator(Declared("PreMarker", {}, {"test.Pre"}));
  const auto catalogue = AttributeCatalogue::FromRegistry(registry);
  const auto plan = [&](const AnnotatorCosts &costs) {
    return Steps(
        PlanAttributes({"mark"}, catalogue, registry, PlanInputs{}, costs));
  };
  using Names = std::vector<std::string>;
  // Unmeasured: the fewest steps, then the first by name.
  EXPECT_EQ(plan({}), (Names{"FastMarker", "Labeller"}));
  EXPECT_EQ(plan({{"FastMarker", 50},
                  {"SlowMarker", 5},
                  {"TwoStepMarker", 1},
                  {"PreMarker", 1}}),
            (Names{"PreMarker", "TwoStepMarker", "Labeller"}));
  EXPECT_EQ(plan({{"FastMarker", 50},
                  {"SlowMarker", 5},
                  {"TwoStepMarker", 4},
                  {"PreMarker", 4}}),
            (Names{"SlowMarker", "Labeller"}));
  // An unmeasured producer counts as the measured ones' mean (20 ms here).
  EXPECT_EQ(
      plan({{"SlowMarker", 30}, {"TwoStepMarker", 10}, {"PreMarker", 20}}),
      (Names{"FastMarker", "Labeller"}));
}

TEST(QueryPlan, PercasRunProfilesStepsAndPercasPlanTakesTheCosts) {
  const std::string dir = test::TempDir("plan_costs");
  auto r = test::RunTool("percas",
                         {"synth", "--out", dir + "/frames", "--frames", "3",
                          "--width", "160", "--height", "120", "--seed", "5"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::RunTool("percas",
                    {"run", test::SourceDir() + "/pipelines/tabletop.yaml",
                     "--input", dir + "/frames/pcd", "-q", "-o",
                     dir + "/out.jsonl", "--profile", dir + "/costs.json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json profile = json::parse(test::ReadTextFile(dir + "/costs.json"));
  EXPECT_EQ(profile["frames"], 2); // the first frame warms up
  ASSERT_TRUE(profile["annotators"].contains("NormalEstimator"))
      << profile.dump();
  EXPECT_GT(profile["annotators"]["NormalEstimator"]["mean_ms"].get<double>(),
            0);
  EXPECT_EQ(profile["annotators"]["NormalEstimator"]["runs"], 2);
  const AnnotatorCosts costs = LoadAnnotatorCosts(dir + "/costs.json");
  EXPECT_EQ(costs.count("ColorAnnotator"), 1u);
  r = test::RunTool("percas", {"plan", R"({"detect": {"color": "red"}})",
                               "--costs", dir + "/costs.json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("ColorAnnotator"), std::string::npos) << r.out;
  test::WriteTextFile(dir + "/bad.json",
                      R"({"annotators": {"ColorAnnotator": {"mean_ms": -1}}})");
  r = test::RunTool("percas", {"plan", R"({"detect": {"color": "red"}})",
                               "--costs", dir + "/bad.json"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("bad.json: annotators.ColorAnnotator.mean_ms: expected "
                       "a number of milliseconds"),
            std::string::npos)
      << r.err;
}

TEST(ObjectAttributes,
     AreReadFromTheLastAnnotationOfEachDeclaredTypeWithProvenance) {
  Cas cas;
  cas.set_frame_index(7);
  cas.set_frame_id("frame_0007");
  cas.set_stamp_ns(123);
  Hypothesis &h = cas.AddHypothesis({0, 1, 2}, Roi{});
  cas.set_producer("colors");
  ColorLabels old_colors;
  old_colors.colors = {ColorName::kGreen};
  cas.Annotate(h, std::move(old_colors), 0.4f);
  ColorLabels colors;
  colors.colors = {ColorName::kRed, ColorName::kWhite};
  cas.Annotate(h, std::move(colors), 0.9f);
  cas.set_producer("geometry");
  SizeLabel size;
  size.size = SizeName::kSmall;
  size.volume_litres = 0.25f;
  cas.Annotate(h, std::move(size), 1.0f);
  const std::vector<AttributeSource> sources = {
      ParseAttributeSource("color", "percas.ColorLabels.colors", false),
      ParseAttributeSource("volume_l", "percas.SizeLabel.volume_litres", true),
      ParseAttributeSource("shape", "percas.ShapeLabel.shape", false)};
  const auto attributes = AttributesOf(cas, h, sources);
  ASSERT_EQ(attributes.size(), 3u);
  EXPECT_EQ(attributes[0].value, "red");
  EXPECT_EQ(attributes[1].value, "white");
  EXPECT_FLOAT_EQ(attributes[0].confidence, 0.9f);
  EXPECT_EQ(attributes[0].annotator, "colors");
  EXPECT_EQ(attributes[0].frame_id, "frame_0007");
  EXPECT_EQ(attributes[0].stamp_ns, 123);
  EXPECT_EQ(attributes[2].key, "volume_l");
  EXPECT_NEAR(attributes[2].number, 0.25, 1e-6);
  EXPECT_TRUE(attributes[2].numeric());

  // A later sighting without a shape keeps the old shape, replaces colours.
  ObjectAttribute shape;
  shape.key = "shape";
  shape.value = "cylinder";
  ObjectAttribute blue;
  blue.key = "color";
  blue.value = "blue";
  const auto merged =
      MergeAttributes({shape, attributes[0], attributes[1]}, {blue});
  ASSERT_EQ(merged.size(), 2u);
  EXPECT_EQ(merged[0].value, "cylinder");
  EXPECT_EQ(merged[1].value, "blue");
  EXPECT_THROW(ParseAttributeSource("x", "nodot", false), ConfigError);
}

std::vector<std::string> Ids(const ObjectQueryResult &r) {
  std::vector<std::string> ids;
  for (const auto &m : r.objects)
    ids.push_back(m.id);
  return ids;
}

TEST(SqliteQueries, GiveTheReferenceScansAnswerFromTheIndexAlone) {
  const std::string dir = test::TempDir("query_sqlite");
  const auto objects = RandomObjects(800, 5);
  auto memory = OpenMemory(dir + "/memory.db");
  memory->PutObjects(objects);
  // Replacing an object replaces its index rows: the last state and values
  // count.
  memory->PutObject(objects[3]);
  const std::vector<std::string> queries = {
      R"({"detect": {"color": "red"}})",
      R"({"detect": {"color": "red", "shape": "cylinder"}})",
      R"({"detect": {"color": "red", "shape": "cylinder", "location": "table"}})",
      R"({"detect": {"color": "blue", "volume_l": {"<": 0.5}, "state": "any"}})",
      R"({"detect": {"shape": "sphere", "volume_l": {">=": 1.5, "<": 1.8}, "state": "gone"}})",
      R"({"detect": {"color": {"!=": "red"}, "shape": "box"}})",
      R"({"detect": {"color": "green", "shape": "box", "match": "partial", "limit": 20}})",
      R"({"detect": {"color": "white", "seen_after": 800, "seen_before": 1500}})",
      R"({"detect": {"state": "occluded"}})",
      R"({"detect": {"color": "red", "shape": "cylinder", "volume_l": 0.5}})",
      // Pages (the memory browser's listing): pushed down to SQL when there is no evidence.
      R"({"detect": {"state": "any", "limit": 25, "offset": 50}})",
      R"({"detect": {"state": "occluded", "limit": 10}})",
      R"({"detect": {"state": "any", "seen_after": 800, "limit": 7, "offset": 2}})",
      R"({"detect": {"color": "red", "limit": 5, "offset": 3}})",
  };
  for (const auto &text : queries) {
    const ObjectQuery q = ParseJsonQuery(text).detect();
    const ObjectQueryResult reference = MatchObjects(objects, q);
    const ObjectQueryResult stored = memory->FindObjects(q);
    EXPECT_EQ(Ids(stored), Ids(reference)) << text;
    if (q.limit) {
      // A page is that slice of the whole ranked answer.
      ObjectQuery whole = q;
      whole.limit = whole.offset = 0;
      const auto all = Ids(MatchObjects(objects, whole));
      ASSERT_GE(all.size(), q.offset + q.limit) << text;
      EXPECT_EQ(Ids(stored), std::vector<std::string>(all.begin() + static_cast<std::ptrdiff_t>(q.offset),
                                                      all.begin() + static_cast<std::ptrdiff_t>(q.offset + q.limit)))
          << text;
    }
    // The index narrows what is loaded; the scan looks at every object in the
    // states asked.
    if (!q.where.empty() && !q.partial && !q.limit &&
        q.where[0].op == AttributeConstraint::Op::kEq) {
      EXPECT_EQ(stored.examined,
                static_cast<std::int64_t>(stored.objects.size()))
          << text;
      EXPECT_LT(stored.examined, reference.examined) << text;
    }
  }
  // One object by identity (examine's lookup), and none for an unknown one.
  const auto found = memory->FindObject(objects[7].id);
  ASSERT_TRUE(found.has_value());
  EXPECT_EQ(found->last_seen_ns, objects[7].last_seen_ns);
  EXPECT_EQ(found->attributes.size(), objects[7].attributes.size());
  EXPECT_FALSE(memory->FindObject("obj-none").has_value());
  // Two evidences on 800 objects: a few dozen answers, each with its values and
  // provenance.
  const auto answer = memory->FindObjects(ParseJsonQuery(queries[1]).detect());
  ASSERT_FALSE(answer.objects.empty());
  ASSERT_LT(answer.objects.size(), 80u);
  for (const auto &m : answer.objects) {
    EXPECT_EQ(m.state, "present");
    EXPECT_EQ(m.matched, 2);
  }
  const json j =
      json::parse(AnswerJson(answer, test::RandomObjectsCatalogue(), 2000));
  EXPECT_EQ(j["examined"], answer.examined);
  const auto &first = j["objects"][0];
  EXPECT_EQ(first["identity"], answer.objects[0].id);
  EXPECT_TRUE(first["color"].is_array());
  EXPECT_EQ(first["shape"], "cylinder");
  EXPECT_EQ(first["pose"]["frame"], "world");
  EXPECT_NEAR(first["provenance"]["shape"][0]["age_s"].get<double>(),
              (2000 - answer.objects[0].last_seen_ns) * 1e-9, 1e-12);
}

TEST(MongoQueries, GiveTheReferenceScansAnswerThroughTheServersIndexes) {
  const std::string uri = test::TestDatabaseUri("query_mongo");
  if (uri.empty())
    GTEST_SKIP()
        << "no MongoDB server for this test run (scripts/test-mongodb.sh)";
  const auto objects = RandomObjects(300, 8);
  auto memory = OpenMemory(uri);
  memory->PutObjects(objects);
  for (
      const char *text :
      {R"({"detect": {"color": "red", "shape": "cylinder"}})",
       R"({"detect": {"color": "blue", "volume_l": {"<": 0.5}, "state": "any"}})",
       R"({"detect": {"color": {"!=": "red"}, "shape": "box"}})",
       R"({"detect": {"color": "green", "shape": "box", "match": "partial"}})",
       R"({"detect": {"state": "any", "limit": 20, "offset": 40}})"}) {
    const ObjectQuery q = ParseJsonQuery(text).detect();
    const ObjectQueryResult stored = memory->FindObjects(q);
    EXPECT_EQ(Ids(stored), Ids(MatchObjects(objects, q))) << text;
  }
  const ObjectQuery two =
      ParseJsonQuery(R"({"detect": {"color": "red", "shape": "cylinder"}})")
          .detect();
  const auto answer = memory->FindObjects(two);
  EXPECT_EQ(answer.examined, static_cast<std::int64_t>(answer.objects.size()));
  // One object by identity (examine's lookup), and none for an unknown one.
  const auto found = memory->FindObject(objects[7].id);
  ASSERT_TRUE(found.has_value());
  EXPECT_EQ(found->state, objects[7].state);
  EXPECT_EQ(found->attributes.size(), objects[7].attributes.size());
  EXPECT_FALSE(memory->FindObject("obj-none").has_value());
}

// What percas before summaries left: no object_summaries, attribute rows
// without their object's integer key, the value indexes without it.
constexpr const char *kDowngradeToVersion3 =
    "DROP TABLE object_summaries; DROP INDEX object_attributes_by_value; DROP "
    "INDEX object_attributes_by_number; ALTER TABLE object_attributes DROP "
    "COLUMN object_key; CREATE INDEX object_attributes_by_value ON "
    "object_attributes(key, value, state); CREATE INDEX "
    "object_attributes_by_number ON object_attributes(key, state, number); "
    "UPDATE percas_meta SET value = '3' WHERE key = 'schema_version';";

TEST(SqliteQueries, AVersion1MemoryIsUpgradedAndItsObjectsIndexed) {
  const std::string dir = test::TempDir("query_upgrade");
  const std::string path = dir + "/old.db";
  const auto objects = RandomObjects(50, 9);
  {
    auto memory = OpenMemory(path);
    for (const auto &o : objects)
      memory->PutObject(o);
  }
  // What percas before queries left: no attribute index, schema version 1.
  sqlite3 *db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  std::string downgrade = "DROP TABLE object_attributes; DROP TABLE jobs; DROP TABLE object_summaries; "
                          "UPDATE percas_meta SET value = '1' WHERE key = "
                          "'schema_version';";
  for (const char *column : {"pose_frame", "px", "py", "pz", "qx", "qy", "qz",
                             "qw", "ex", "ey", "ez"}) {
    downgrade += std::string("ALTER TABLE objects DROP COLUMN ") + column + ";";
  }
  ASSERT_EQ(sqlite3_exec(db, downgrade.c_str(), nullptr, nullptr, nullptr),
            SQLITE_OK)
      << sqlite3_errmsg(db);
  sqlite3_close(db);
  const ObjectQuery q =
      ParseJsonQuery(R"({"detect": {"color": "red", "state": "any"}})")
          .detect();
  const auto expected = Ids(MatchObjects(objects, q));
  ASSERT_FALSE(expected.empty());
  // Read-only, it is read as it is (by scanning); opened to write, upgraded.
  EXPECT_EQ(Ids(OpenMemory(path, MemoryAccess::kReadOnly)->FindObjects(q)),
            expected);
  EXPECT_EQ(Ids(OpenMemory(path)->FindObjects(q)), expected);
  const auto upgraded =
      OpenMemory(path, MemoryAccess::kReadOnly)->FindObjects(q);
  EXPECT_EQ(Ids(upgraded), expected);
  EXPECT_EQ(upgraded.examined, static_cast<std::int64_t>(expected.size()));
  // The poses came over from the documents.
  ASSERT_FALSE(upgraded.objects.empty());
  for (const auto &m : upgraded.objects)
    EXPECT_EQ(m.pose.frame, "world") << m.id;
}

TEST(SqliteQueries, AVersion2MemoryGainsExtentColumnsKnownFromNewSightings) {
  const std::string dir = test::TempDir("query_upgrade2");
  const std::string path = dir + "/v2.db";
  auto objects = RandomObjects(20, 4);
  {
    auto memory = OpenMemory(path);
    for (const auto &o : objects)
      memory->PutObject(o);
  }
  // What percas before extents left: version 2, no extent columns, and
  // documents whose poses have none.
  sqlite3 *db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  const std::string downgrade = std::string(kDowngradeToVersion3) +
      "UPDATE percas_meta SET value = '2' WHERE key = 'schema_version'; DROP "
      "TABLE jobs; ALTER TABLE objects DROP COLUMN ex; "
      "ALTER TABLE objects DROP COLUMN ey; ALTER TABLE objects DROP COLUMN ez;";
  ASSERT_EQ(sqlite3_exec(db, downgrade.c_str(), nullptr, nullptr, nullptr), SQLITE_OK)
      << sqlite3_errmsg(db);
  sqlite3_close(db);
  const ObjectQuery q =
      ParseJsonQuery(R"({"detect": {"location": "table", "state": "any"}})")
          .detect();
  const auto expected = Ids(MatchObjects(objects, q));
  ASSERT_FALSE(expected.empty());
  // Read-only, it is answered from the documents (these, written by this
  // percas, hold extents; a real version 2 file's do not).
  const auto read_only =
      OpenMemory(path, MemoryAccess::kReadOnly)->FindObjects(q);
  EXPECT_EQ(Ids(read_only), expected);
  EXPECT_EQ(read_only.examined, static_cast<std::int64_t>(objects.size()));
  // No job queue before the upgrade: said, not crashed.
  EXPECT_THROW(OpenMemory(path, MemoryAccess::kReadOnly)->ListJobs(),
               ConfigError);
  {
    auto memory = OpenMemory(path); // upgraded, with a job queue
    memory->PutObject(objects[0]);
    EXPECT_TRUE(memory->EnqueueJob(JobSpec{"p", "s", "scene", "", 0}, 1));
  }
  const auto upgraded =
      OpenMemory(path, MemoryAccess::kReadOnly)->FindObjects(q);
  EXPECT_EQ(Ids(upgraded), expected);
  const ObjectQuery every =
      ParseJsonQuery(R"({"detect": {"state": "any"}})").detect();
  const auto all =
      OpenMemory(path, MemoryAccess::kReadOnly)->FindObjects(every);
  ASSERT_EQ(all.objects.size(), objects.size());
  for (const auto &m : all.objects) {
    // Rewritten since the upgrade: its extent; the others' columns default to
    // zeros.
    EXPECT_EQ(m.pose.extent, m.id == objects[0].id ? objects[0].pose.extent
                                                   : Eigen::Vector3d::Zero())
        << m.id;
  }
  const auto again =
      OpenMemory(path, MemoryAccess::kReadOnly)->FindObject(objects[0].id);
  ASSERT_TRUE(again.has_value());
  EXPECT_EQ(again->pose.extent, objects[0].pose.extent);
}

// Version 3 answered from its attribute rows and pose columns; version 4
// answers from one summary row per object, built from those at the upgrade.
TEST(SqliteQueries, AVersion3MemoryGainsSummariesAndAnswersTheSame) {
  const std::string path = test::TempDir("query_upgrade3") + "/v3.db";
  const auto objects = RandomObjects(300, 12);
  {
    auto memory = OpenMemory(path);
    memory->PutObjects(objects);
  }
  sqlite3 *db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, kDowngradeToVersion3, nullptr, nullptr, nullptr),
            SQLITE_OK)
      << sqlite3_errmsg(db);
  sqlite3_close(db);
  const ObjectQuery q = ParseJsonQuery(
      R"({"detect": {"color": "red", "shape": "box", "state": "any"}})")
                            .detect();
  const auto expected = MatchObjects(objects, q);
  ASSERT_FALSE(expected.objects.empty());
  const auto read_only =
      OpenMemory(path, MemoryAccess::kReadOnly)->FindObjects(q);
  EXPECT_EQ(Ids(read_only), Ids(expected));
  EXPECT_EQ(read_only.examined, static_cast<std::int64_t>(objects.size()));
  OpenMemory(path); // upgraded
  const auto upgraded =
      OpenMemory(path, MemoryAccess::kReadOnly)->FindObjects(q);
  ASSERT_EQ(Ids(upgraded), Ids(expected));
  EXPECT_EQ(upgraded.examined,
            static_cast<std::int64_t>(expected.objects.size()));
  for (std::size_t k = 0; k < upgraded.objects.size(); ++k) {
    const auto &got = upgraded.objects[k];
    const auto &want = expected.objects[k];
    EXPECT_EQ(got.pose.extent, want.pose.extent) << got.id;
    EXPECT_EQ(got.pose.position, want.pose.position) << got.id;
    ASSERT_EQ(got.attributes.size(), want.attributes.size()) << got.id;
    for (std::size_t a = 0; a < got.attributes.size(); ++a) {
      EXPECT_EQ(got.attributes[a].key, want.attributes[a].key);
      EXPECT_EQ(got.attributes[a].value, want.attributes[a].value);
      EXPECT_EQ(got.attributes[a].annotator, want.attributes[a].annotator);
      EXPECT_EQ(got.attributes[a].frame_id, want.attributes[a].frame_id);
      EXPECT_EQ(got.attributes[a].stamp_ns, want.attributes[a].stamp_ns);
      EXPECT_FLOAT_EQ(got.attributes[a].confidence,
                      want.attributes[a].confidence);
    }
  }
}

// A summary row is read from a file like any other input: damage is an
// error naming the file and the object, not a crash or a wrong answer.
TEST(SqliteQueries, ADamagedSummaryIsAnErrorNamingTheObject) {
  const std::string path = test::TempDir("query_damaged_summary") + "/m.db";
  const auto objects = RandomObjects(20, 3);
  OpenMemory(path)->PutObjects(objects);
  sqlite3 *db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  const std::string damage =
      "UPDATE object_summaries SET attributes = substr(attributes, 1, 9) "
      "WHERE id = '" + objects[4].id + "';";
  ASSERT_EQ(sqlite3_exec(db, damage.c_str(), nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(db);
  const ObjectQuery every =
      ParseJsonQuery(R"({"detect": {"state": "any"}})").detect();
  try {
    OpenMemory(path, MemoryAccess::kReadOnly)->FindObjects(every);
    FAIL() << "a damaged summary was read";
  } catch (const IoError &e) {
    EXPECT_NE(std::string(e.what()).find(path + ": stored object '" +
                                         objects[4].id +
                                         "': damaged attribute blob"),
              std::string::npos)
        << e.what();
  }
}

TEST(ObjectDocuments, KeepPoseAndAttributesAndReadOldDocumentsWithout) {
  const auto objects = RandomObjects(3, 2);
  for (const auto &o : objects) {
    const auto bytes = EncodeObjectDocument(o);
    const StoredObject back = DecodeObjectDocument(bytes.data(), bytes.size());
    EXPECT_EQ(back.pose.frame, "world");
    EXPECT_EQ(back.pose.position, o.pose.position);
    EXPECT_EQ(back.pose.extent, o.pose.extent);
    ASSERT_EQ(back.attributes.size(), o.attributes.size());
    for (std::size_t i = 0; i < o.attributes.size(); ++i) {
      EXPECT_EQ(back.attributes[i].key, o.attributes[i].key);
      EXPECT_EQ(back.attributes[i].value, o.attributes[i].value);
      EXPECT_FLOAT_EQ(back.attributes[i].confidence,
                      o.attributes[i].confidence);
    }
  }
  // A pose as objects stored it before extents: read, with the extent not
  // known.
  {
    bson_t *legacy = BCON_NEW(
        "identity", BCON_UTF8("obj-legacy"), "state", BCON_UTF8("present"),
        "first_seen_ns", BCON_INT64(1), "last_seen_ns", BCON_INT64(2), "pose",
        "{", "frame", BCON_UTF8("world"), "position", "[", BCON_DOUBLE(0.5),
        BCON_DOUBLE(0.25), BCON_DOUBLE(0.75), "]", "orientation", "[",
        BCON_DOUBLE(0), BCON_DOUBLE(0), BCON_DOUBLE(0), BCON_DOUBLE(1), "]",
        "}");
    const StoredObject old =
        DecodeObjectDocument(bson_get_data(legacy), legacy->len);
    bson_destroy(legacy);
    EXPECT_EQ(old.pose.frame, "world");
    EXPECT_EQ(old.pose.position, Eigen::Vector3d(0.5, 0.25, 0.75));
    EXPECT_EQ(old.pose.extent, Eigen::Vector3d::Zero());
  }
  StoredObject bare;
  bare.id = "old";
  bare.state = "gone";
  const auto bytes = EncodeObjectDocument(bare);
  const StoredObject back = DecodeObjectDocument(bytes.data(), bytes.size());
  EXPECT_TRUE(back.attributes.empty());
  EXPECT_TRUE(back.pose.frame.empty());
}

// The whole chain as a user runs it: generated sequences through the
// tabletop pipeline into a memory, then detect for each visible object by
// its true colour; colour and shape; colour, shape and size. Precision and
// recall per number of evidences, and how many objects each examined.
TEST(QueryCli,
     DetectPrecisionAndRecallByNumberOfEvidencesOnGeneratedSequences) {
  const std::string dir = test::TempDir("query_cli");
  const auto registry = test::RegistryWithTestPlugins();
  const AttributeCatalogue catalogue =
      AttributeCatalogue::FromRegistry(*registry);
  const std::vector<std::string> keys = {"color", "shape", "size"};
  struct Tally {
    int asked = 0, found = 0, answers = 0, right = 0;
    std::int64_t examined = 0;
  };
  Tally by_evidences[3];
  // Two-evidence queries on sequences without staged look-alikes (whose
  // copies all rightly match): the issue's "examined <= 2" target.
  Tally distinct;
  std::int64_t examined_not_answered = 0;
  std::string memory, one_query;
  std::string one_answer;
  const std::vector<std::pair<std::string, std::string>> runs = {
      {"11", "0.4"}, {"13", "0.4"}, {"17", "0.4"},
      {"19", "0"},   {"23", "0"},   {"29", "0"}};
  for (const auto &[seed, look_alikes] : runs) {
    const std::string seq = dir + "/seq" + seed;
    auto r = test::RunTool(
        "percas",
        {"synth",         "--sequence", "--out",         seq,
         "--frames",      "12",         "--event-every", "2",
         "--width",       "320",        "--height",      "240",
         "--seed",        seed,         "--min-objects", "4",
         "--max-objects", "6",          "--look-alikes", look_alikes});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    memory = "sqlite:" + seq + "/memory.db";
    r = test::RunTool("percas",
                      {"run", test::SourceDir() + "/pipelines/tabletop.yaml",
                       "--input", seq + "/pcd", "--memory", memory, "-q", "-o",
                       seq + "/out.jsonl"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    std::vector<std::string> truths;
    for (const auto &e : fs::directory_iterator(seq + "/truth"))
      truths.push_back(e.path().string());
    std::sort(truths.begin(), truths.end());
    const json truth = json::parse(test::ReadTextFile(truths.back()));
    const auto store = OpenMemory(memory, MemoryAccess::kReadOnly);
    const auto position = [](const json &p) {
      return Eigen::Vector3d(p[0].get<double>(), p[1].get<double>(),
                             p[2].get<double>());
    };
    for (const auto &object : truth["objects"]) {
      if (object["visible_points"].get<int>() < 300)
        continue;
      const Eigen::Vector3d where = position(object["pose_world"]["position"]);
      for (std::size_t k = 1; k <= keys.size(); ++k) {
        Tally &t = by_evidences[k - 1];
        json body = json::object();
        for (std::size_t i = 0; i < k; ++i)
          body[keys[i]] = object[keys[i]];
        const std::string text = json{{"detect", body}}.dump();
        const Query query = ParseJsonQuery(text);
        query.Validated(catalogue);
        const ObjectQueryResult answer = AnswerQuery(query, *store);
        ++t.asked;
        t.examined += answer.examined;
        examined_not_answered +=
            answer.examined - static_cast<std::int64_t>(answer.objects.size());
        if (k == 2 && look_alikes == "0") {
          ++distinct.asked;
          distinct.examined += answer.examined;
        }
        bool hit = false;
        for (const ObjectMatch &m : answer.objects) {
          ++t.answers;
          EXPECT_EQ(m.state, "present");
          // Right when some object with those values stands there.
          bool explained = false;
          for (const auto &other : truth["objects"]) {
            bool same = true;
            for (std::size_t i = 0; i < k; ++i)
              same &= other[keys[i]] == object[keys[i]];
            explained |= same && (m.pose.position -
                                  position(other["pose_world"]["position"]))
                                         .norm() < 0.05;
          }
          t.right += explained;
          hit |= (m.pose.position - where).norm() < 0.05;
        }
        t.found += hit;
        if (k == 2 && one_query.empty()) {
          one_query = text;
          one_answer = AnswerJson(answer, catalogue, 0);
        }
      }
    }
  }
  for (std::size_t k = 1; k <= keys.size(); ++k) {
    const Tally &t = by_evidences[k - 1];
    std::printf("detect by %zu true value(s): recall %.2f (%d/%d), precision "
                "%.2f (%d/%d), examined %.2f per query\n",
                k, static_cast<double>(t.found) / t.asked, t.found, t.asked,
                t.answers ? static_cast<double>(t.right) / t.answers : 0.0,
                t.right, t.answers, static_cast<double>(t.examined) / t.asked);
    ASSERT_GE(t.asked, 4);
    EXPECT_GE(static_cast<double>(t.found) / t.asked, 0.6) << k << " evidences";
    EXPECT_GE(t.answers ? static_cast<double>(t.right) / t.answers : 0.0,
              k == 1 ? 0.7 : 0.8)
        << k << " evidences";
  }
  // The index examines only objects that match: every one is an answer.
  EXPECT_EQ(examined_not_answered, 0);
  // The issue's target: a two-evidence query examines at most two objects on
  // average (PERCAP examined up to 5 of 19 hypotheses).
  ASSERT_GE(distinct.asked, 4);
  std::printf("two evidences without staged look-alikes: examined %.2f per "
              "query (%d queries)\n",
              static_cast<double>(distinct.examined) / distinct.asked,
              distinct.asked);
  EXPECT_LE(static_cast<double>(distinct.examined) / distinct.asked, 2.0);

  // The CLI gives the library's answer (ages aside).
  ASSERT_FALSE(one_query.empty());
  {
    const std::string last_memory = dir + "/seq11/memory.db";
    const auto r =
        test::RunTool("percas", {"query", "sqlite:" + last_memory, one_query});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const json cli = json::parse(r.out);
    const json lib = json::parse(one_answer);
    ASSERT_EQ(cli["objects"].size(), lib["objects"].size());
    for (std::size_t i = 0; i < lib["objects"].size(); ++i) {
      EXPECT_EQ(cli["objects"][i]["identity"], lib["objects"][i]["identity"]);
    }
    EXPECT_EQ(cli["examined"], lib["examined"]);
  }

  auto r = test::RunTool("percas",
                         {"query", memory, R"({"detect": {"logo": "x"}})"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("unknown attribute 'logo' (known: color,"),
            std::string::npos)
      << r.err;
  r = test::RunTool(
      "percas", {"query", dir + "/none.db", R"({"detect": {"color": "red"}})"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("no such memory"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir + "/none.db"));
}

// A detect that nothing remembered answers says what looking again takes:
// the steps `percas run --query` would run on live frames.
TEST(QueryCli, AnAnswerWithoutObjectsCarriesThePlanOfALiveLook) {
  const std::string path = test::TempDir("query_plan_answer") + "/m.db";
  OpenMemory(path)->PutObjects(RandomObjects(60, 21));
  auto r = test::RunTool("percas", {"query", path, R"({"detect": {"color": "red", "state": "any"}})"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  json answer = json::parse(r.out);
  ASSERT_FALSE(answer["objects"].empty());
  EXPECT_FALSE(answer.contains("plan")) << r.out;  // answered from memory
  r = test::RunTool("percas", {"query", path, R"({"detect": {"color": "red", "volume_l": {"<": -1}}})"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  answer = json::parse(r.out);
  EXPECT_TRUE(answer["objects"].empty());
  ASSERT_TRUE(answer.contains("plan")) << r.out;
  std::vector<std::string> steps;
  for (const auto &step : answer["plan"]) steps.push_back(step["annotator"]);
  // The same steps as `percas plan` gives for that query.
  const auto planned = test::RunTool("percas", {"plan", R"({"detect": {"color": "red", "volume_l": {"<": -1}}})"});
  ASSERT_EQ(planned.exit_code, 0) << planned.err;
  for (const char *annotator : {"ColorAnnotator", "GeometryAnnotator"}) {
    EXPECT_NE(std::find(steps.begin(), steps.end(), annotator), steps.end()) << r.out;
  }
  for (const auto &step : steps) {
    EXPECT_NE(planned.out.find("annotator: " + step), std::string::npos) << step << "\n" << planned.out;
  }
}

// Plan, run and answer in one command: the planned pipeline finds the
// objects the shipped tabletop pipeline finds, and leaves nothing behind.
TEST(QueryCli, RunWithAQueryPlansRunsAndAnswers) {
  const std::string dir = test::TempDir("query_run");
  auto r = test::RunTool("percas",
                         {"synth", "--out", dir + "/scenes", "--frames", "2",
                          "--width", "320", "--height", "240", "--seed", "4"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string query = R"({"detect": {"state": "any"}})";
  r = test::RunTool("percas",
                    {"run", "--query", query, "--input", dir + "/scenes/pcd"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json planned = json::parse(r.out);
  r = test::RunTool("percas",
                    {"run", test::SourceDir() + "/pipelines/tabletop.yaml",
                     "--query", query, "--input", dir + "/scenes/pcd",
                     "--memory", "sqlite:" + dir + "/kept.db"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json shipped = json::parse(r.out);
  ASSERT_GE(planned["objects"].size(), 2u);
  // Every object the planned pipeline remembers, the shipped one does too
  // (which also finds flat objects the query did not need). Within 5 cm:
  // the plan follows required reads only, so a round object's box is not
  // completed from a 3-D fit (GeometryAnnotator's optional PrimitiveFit).
  for (const auto &p : planned["objects"]) {
    const auto &a = p["pose"]["position"];
    bool seen = false;
    for (const auto &o : shipped["objects"]) {
      const auto &b = o["pose"]["position"];
      seen |= std::hypot(a[0].get<double>() - b[0].get<double>(),
                         a[1].get<double>() - b[1].get<double>(),
                         a[2].get<double>() - b[2].get<double>()) < 0.05;
    }
    EXPECT_TRUE(seen) << p.dump();
  }
  EXPECT_TRUE(fs::exists(dir + "/kept.db")); // a memory of the user's stays
  for (const auto &o : shipped["objects"])
    EXPECT_TRUE(o.contains("color")) << o.dump();
  r = test::RunTool("percas", {"run", "--input", dir + "/scenes/pcd"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(
      r.err.find("a pipeline descriptor is needed (or --query to plan one)"),
      std::string::npos)
      << r.err;
}

} // namespace
} // namespace percas
