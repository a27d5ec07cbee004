#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "commands.h"
#include "percas/annotator/services.h"
#include "percas/error.h"
#include "percas/memory/perceptual_memory.h"
#include "percas/query/query.h"
#include "percas/query/query_plan.h"

namespace percas::cli {

namespace {

// The query's text: the argument, or the file an @FILE argument names.
std::string QueryText(const std::string& argument) {
  if (argument.empty() || argument[0] != '@') return argument;
  std::ifstream in(argument.substr(1));
  if (!in) throw ConfigError(argument.substr(1) + ": cannot read the query file");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

}  // namespace

int PlanForQuery(const Registry& registry, const QueryArguments& args) {
  const std::string text = QueryText(args.query);
  SourceKind source = SourceKind::kPcd;
  const auto& names = PercasEnumNames(SourceKind{});
  for (std::size_t k = 0; k < names.size(); ++k) {
    if (names[k] == args.source) source = static_cast<SourceKind>(k);
  }
  const QueryPlan plan = PlanQuery(ParseJsonQuery(text), AttributeCatalogue::FromRegistry(registry), registry, source);
  std::cout << PlanDescriptor(plan, text, source);
  return kExitOk;
}

int RunForQuery(const Registry& registry, RunArguments args) {
  const std::string text = QueryText(args.query);
  const AttributeCatalogue catalogue = AttributeCatalogue::FromRegistry(registry);
  const Query query = ParseJsonQuery(text);
  query.Validated(catalogue);
  const std::filesystem::path scratch =
      std::filesystem::temp_directory_path() / ("percas-query-" + std::to_string(SystemClockNs()));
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
    std::ofstream(args.pipeline) << PlanDescriptor(PlanQuery(query, catalogue, registry, SourceKind::kAuto), text,
                                                   SourceKind::kAuto);
  }
  // Without a memory of the user's, the run's perception lives only as long
  // as the answer needs it.
  if (args.memory.empty()) args.memory = "sqlite:" + (scratch / "memory.db").string();
  if (args.output.empty()) args.output = (scratch / "frames.jsonl").string();
  args.quiet = true;
  if (const int rc = Run(registry, args); rc != kExitOk) return rc;
  const auto memory = OpenMemory(args.memory, MemoryAccess::kReadOnly);
  std::cout << AnswerJson(memory->FindObjects(query.detect()), catalogue, SystemClockNs()) << "\n";
  return kExitOk;
}

int QueryMemory(const Registry& registry, const QueryArguments& args) {
  const std::string text = QueryText(args.query);
  const AttributeCatalogue catalogue = AttributeCatalogue::FromRegistry(registry);
  const Query query = ParseJsonQuery(text);
  query.Validated(catalogue);
  // Read-only: a query never creates or changes a memory.
  const auto memory = OpenMemory(args.memory, MemoryAccess::kReadOnly);
  const ObjectQueryResult result = memory->FindObjects(query.detect());
  std::cout << AnswerJson(result, catalogue, SystemClockNs()) << "\n";
  return kExitOk;
}

}  // namespace percas::cli
