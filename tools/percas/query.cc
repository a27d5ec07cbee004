#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.h"
#include "percas/pipeline/pipeline_loader.h"
#include "percas/annotator/services.h"
#include "percas/error.h"
#include "percas/memory/perceptual_memory.h"
#include "percas/query/examine.h"
#include "percas/query/expectations.h"
#include "percas/query/knowledge_base.h"
#include "percas/query/query.h"
#include "percas/query/query_plan.h"
#include "percas/world/semantic_map.h"

namespace percas::cli {

namespace {

// The query's text: the argument, or the file an @FILE argument names.
std::string QueryText(const std::string &argument) {
  if (argument.empty() || argument[0] != '@')
    return argument;
  std::ifstream in(argument.substr(1));
  if (!in)
    throw ConfigError(argument.substr(1) + ": cannot read the query file");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

// A Prolog goal over the memory's facts and the user's rules: the objects
// its bindings name, answered as detect answers them, plus the bindings.
int AskProlog(const AttributeCatalogue &catalogue,
              const PerceptualMemory &memory, const QueryArguments &args,
              const std::string &goal) {
  KnowledgeBase kb(catalogue);
  if (!args.map.empty())
    kb.AssertMap(LoadSemanticMap(args.map));
  for (const auto &rules : args.rules)
    kb.LoadRules(rules);
  std::map<std::string, StoredObject> objects;
  for (StoredObject &o : memory.ListObjects()) {
    kb.Assert(o);
    objects.emplace(o.id, std::move(o));
  }
  const KnowledgeBaseAnswer answer = kb.Ask(goal);
  std::vector<StoredObject> named;
  for (const auto &id : answer.objects)
    named.push_back(objects.at(id));
  ObjectQuery every;
  every.states.clear();
  ObjectQueryResult result = MatchObjects(std::move(named), every);
  // In the order the goal named them, not by recency.
  std::map<std::string, std::size_t> order;
  for (std::size_t k = 0; k < answer.objects.size(); ++k)
    order[answer.objects[k]] = k;
  std::sort(result.objects.begin(), result.objects.end(),
            [&](const ObjectMatch &a, const ObjectMatch &b) {
              return order.at(a.id) < order.at(b.id);
            });
  result.examined = answer.examined;
  // Ordered: the fields in AnswerJson's order, as a JSON query answers them.
  nlohmann::ordered_json out = nlohmann::ordered_json::parse(
      AnswerJson(result, catalogue, SystemClockNs()));
  nlohmann::ordered_json bindings = nlohmann::ordered_json::array();
  for (const auto &solution : answer.solutions) {
    nlohmann::ordered_json b = nlohmann::ordered_json::object();
    for (std::size_t k = 0; k < solution.size() && k < answer.variables.size();
         ++k)
      b[answer.variables[k]] = solution[k];
    bindings.push_back(std::move(b));
  }
  out["bindings"] = std::move(bindings);
  std::cout << out.dump(-1, ' ', false,
                        nlohmann::ordered_json::error_handler_t::replace)
            << "\n";
  return kExitOk;
}

bool IsJson(const std::string &text) {
  const auto first = text.find_first_not_of(" \t\r\n");
  return first != std::string::npos && text[first] == '{';
}

// The kind of a JSON query: its one key (detect, examine, expect).
std::string KindOf(const std::string &text) {
  const auto doc = nlohmann::json::parse(text, nullptr, false);
  return doc.is_object() && doc.size() == 1 ? doc.begin().key() : "";
}

std::optional<SemanticMap> MapOf(const QueryArguments &args) {
  if (args.map.empty())
    return std::nullopt;
  return LoadSemanticMap(args.map);
}

// {"expect": {}} or {"expect": {"region": "counter"}}.
int Expect(const Registry &registry, const QueryArguments &args,
           const std::string &text) {
  const auto doc = nlohmann::json::parse(text);
  const auto &body = doc.at("expect");
  std::string region;
  if (!body.is_object())
    throw ConfigError("query: expect: expected {} or {\"region\": NAME}");
  for (const auto &[key, value] : body.items()) {
    if (key != "region" || !value.is_string())
      throw ConfigError("query: expect." + key +
                        (key == "region" ? ": expected a region's name"
                                         : ": unknown key (expected region)"));
    region = value.get<std::string>();
  }
  if (args.map.empty())
    throw ConfigError("query: expect: needs the semantic map that expects "
                      "the objects (--map FILE)");
  const SemanticMap map = LoadSemanticMap(args.map);
  if (map.expected.empty())
    throw ConfigError(args.map + ": expects no objects (no 'expected' list)");
  const AttributeCatalogue catalogue =
      AttributeCatalogue::FromRegistry(registry);
  const auto memory = OpenMemory(args.memory, MemoryAccess::kReadOnly);
  std::cout << ExpectationJson(
                   CheckExpectations(map, *memory, catalogue, region),
                   catalogue, SystemClockNs())
            << "\n";
  return kExitOk;
}

} // namespace

int PlanForQuery(const Registry &registry, const QueryArguments &args) {
  const std::string text = QueryText(args.query);
  SourceKind source = SourceKind::kPcd;
  const auto &names = PercasEnumNames(SourceKind{});
  for (std::size_t k = 0; k < names.size(); ++k) {
    if (names[k] == args.source)
      source = static_cast<SourceKind>(k);
  }
  const AnnotatorCosts costs =
      args.costs.empty() ? AnnotatorCosts{} : LoadAnnotatorCosts(args.costs);
  const QueryPlan plan =
      PlanQuery(ParseJsonQuery(text),
                AttributeCatalogue::FromRegistry(registry), registry, source,
                costs);
  std::cout << PlanDescriptor(plan, text, source);
  return kExitOk;
}

int RunForQuery(const Registry &registry, RunArguments args) {
  const std::string text = QueryText(args.query);
  const AttributeCatalogue catalogue =
      AttributeCatalogue::FromRegistry(registry);
  const Query query = ParseJsonQuery(text);
  query.Validated(catalogue);
  const std::filesystem::path scratch =
      std::filesystem::temp_directory_path() /
      ("percas-query-" + std::to_string(SystemClockNs()));
  std::filesystem::create_directories(scratch);
  struct Cleanup {
    std::filesystem::path dir;
    ~Cleanup() {
      std::error_code ec;
      std::filesystem::remove_all(dir, ec);
    }
  } cleanup{scratch};
  if (args.pipeline.empty()) {
    args.pipeline = (scratch / "planned.yaml").string();
    std::ofstream(args.pipeline) << PlanDescriptor(
        PlanQuery(query, catalogue, registry, SourceKind::kAuto), text,
        SourceKind::kAuto);
  }
  // Without a memory of the user's, the run's perception lives only as long
  // as the answer needs it.
  if (args.memory.empty())
    args.memory = "sqlite:" + (scratch / "memory.db").string();
  if (args.output.empty())
    args.output = (scratch / "frames.jsonl").string();
  args.quiet = true;
  if (const int rc = Run(registry, args); rc != kExitOk)
    return rc;
  const auto memory = OpenMemory(args.memory, MemoryAccess::kReadOnly);
  std::cout << AnswerJson(AnswerQuery(query, *memory), catalogue,
                          SystemClockNs())
            << "\n";
  return kExitOk;
}

int QueryMemory(const Registry &registry, const QueryArguments &args) {
  const std::string text = QueryText(args.query);
  const AttributeCatalogue catalogue =
      AttributeCatalogue::FromRegistry(registry);
  if (!IsJson(text)) {
    const auto memory = OpenMemory(args.memory, MemoryAccess::kReadOnly);
    return AskProlog(catalogue, *memory, args, text);
  }
  if (!args.rules.empty())
    throw ConfigError(
        "query: --rules applies to Prolog goals, not to a JSON query");
  const std::string kind = KindOf(text);
  if (kind == "expect")
    return Expect(registry, args, text);
  if (kind == "examine") {
    ExamineRequest request = ParseJsonExamine(text);
    request.overrides.insert(request.overrides.end(), args.overrides.begin(),
                             args.overrides.end());
    if (request.via_queue) {
      if (args.pipeline.empty())
        throw ConfigError("query: examine through the queue needs --pipeline FILE, the asynchronous pipeline "
                          "whose workers run it");
      if (!request.overrides.empty())
        throw ConfigError("query: examine through the queue runs the workers' parameters: no --set or \"set\"");
      const PipelineConfig pipeline = LoadPipeline(args.pipeline, registry);
      OpenMemory(args.memory, MemoryAccess::kReadOnly);  // must exist
      const auto memory = OpenMemory(args.memory);
      const ExamineResult result = ExamineViaQueue(*memory, registry, catalogue, pipeline, request);
      std::cout << ExamineJson(result, catalogue, SystemClockNs()) << "\n";
      return result.status == "failed" ? kExitFailure : kExitOk;
    }
    // Examining writes what it finds back, to a memory that must exist.
    OpenMemory(args.memory, MemoryAccess::kReadOnly);
    const auto memory = OpenMemory(args.memory);
    std::cout << ExamineJson(Examine(*memory, registry, catalogue, request),
                             catalogue, SystemClockNs())
              << "\n";
    return kExitOk;
  }
  const Query query = ParseJsonQuery(text);
  query.Validated(catalogue);
  const std::optional<SemanticMap> map = MapOf(args);
  // Read-only: a query never creates or changes a memory.
  const auto memory = OpenMemory(args.memory, MemoryAccess::kReadOnly);
  const ObjectQueryResult result =
      AnswerQuery(query, *memory, map ? &*map : nullptr);
  // Nothing remembered answers it: the answer says what looking again
  // takes, the steps `percas run --query` would run on live frames.
  std::optional<QueryPlan> live;
  if (result.objects.empty())
    live = PlanQuery(query, catalogue, registry);
  std::cout << AnswerJson(result, catalogue, SystemClockNs(),
                          live ? &*live : nullptr)
            << "\n";
  return kExitOk;
}

} // namespace percas::cli
