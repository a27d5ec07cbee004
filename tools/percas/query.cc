#include <fstream>
#include <iostream>
#include <sstream>

#include "commands.h"
#include "percas/annotator/services.h"
#include "percas/error.h"
#include "percas/memory/perceptual_memory.h"
#include "percas/query/query.h"

namespace percas::cli {

int QueryMemory(const Registry& registry, const QueryArguments& args) {
  std::string text = args.query;
  if (!text.empty() && text[0] == '@') {
    std::ifstream in(text.substr(1));
    if (!in) throw ConfigError(text.substr(1) + ": cannot read the query file");
    std::stringstream buffer;
    buffer << in.rdbuf();
    text = buffer.str();
  }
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
