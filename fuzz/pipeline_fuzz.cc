// Pipeline descriptors on hostile text, validated against the shipped
// plugins' declarations (parameters, ranges, choices, contracts).
#include <memory>

#include "fuzz_support.h"
#include "percas/pipeline/pipeline_loader.h"
#include "percas/registry.h"

namespace {

const percas::Registry& ShippedRegistry() {
  static const std::unique_ptr<percas::Registry> registry = [] {
    auto r = std::make_unique<percas::Registry>();
    r->LoadDefaultPlugins(percas::Registry::OnBrokenPlugin::kSkip);
    return r;
  }();
  return *registry;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace percas;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  fuzz::RefusedCleanly("fuzz.yaml", [&] { (void)ParsePipeline(text, "fuzz.yaml", ShippedRegistry()); });
  return 0;
}
