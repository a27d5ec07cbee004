// KnowledgeBase in a build without SWI-Prolog (PERCAS_WITH_PROLOG=OFF): the
// JSON and C++ query front ends work; asking for Prolog says why it cannot.
#include "percas/error.h"
#include "percas/query/knowledge_base.h"

namespace percas {

struct KnowledgeBase::State {};

namespace {
[[noreturn]] void Unavailable() {
  throw ConfigError("Prolog: this percas was built without SWI-Prolog (PERCAS_WITH_PROLOG=OFF); "
                    "JSON queries still work");
}
}  // namespace

bool KnowledgeBase::Available() noexcept { return false; }
KnowledgeBase::KnowledgeBase(const AttributeCatalogue&) { Unavailable(); }
KnowledgeBase::~KnowledgeBase() = default;
void KnowledgeBase::Assert(const StoredObject&) { Unavailable(); }
void KnowledgeBase::Retract(const std::string&) { Unavailable(); }
void KnowledgeBase::AssertMap(const SemanticMap&) { Unavailable(); }
void KnowledgeBase::Sync(const PerceptualMemory&) { Unavailable(); }
std::function<void(const StoredObject&)> KnowledgeBase::Following(PerceptualMemory&,
                                                                  std::function<void(const StoredObject&)>) {
  Unavailable();
}
std::size_t KnowledgeBase::size() const noexcept { return 0; }
void KnowledgeBase::LoadRules(const std::string&) { Unavailable(); }
void KnowledgeBase::LoadRulesText(const std::string&, const std::string&) { Unavailable(); }
KnowledgeBaseAnswer KnowledgeBase::Ask(const std::string&, std::size_t, std::int64_t) const { Unavailable(); }

}  // namespace percas
