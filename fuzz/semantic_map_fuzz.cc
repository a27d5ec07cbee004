// Semantic maps (named regions a location annotator places objects in) on
// hostile YAML.
#include "fuzz_support.h"
#include "percas/world/semantic_map.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace percas;
  const std::string text(reinterpret_cast<const char*>(data), size);
  fuzz::RefusedCleanly("map.yaml", [&] { (void)ParseSemanticMap(text, "map.yaml"); });
  return 0;
}
