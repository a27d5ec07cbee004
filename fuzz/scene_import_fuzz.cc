// `percas memory import` on hostile documents: the first byte picks the
// collection, the rest is the document. What is accepted is read back the
// way replay and `percas memory` read it.
#include <memory>

#include "fuzz_support.h"
#include "percas/memory/perceptual_memory.h"
#include "percas/memory/scene_codec.h"
#include "percas/registry.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace percas;
  if (size < 1) return 0;
  static const Registry registry;  // built-in types only: unknown ones stay opaque
  const char* collections[] = {"scenes", "scene_layers", "objects"};
  const char* collection = collections[data[0] % 3];
  ++data;
  --size;
  // The scene codec alone, as replay meets a stored document.
  fuzz::RefusedCleanly("", [&] { (void)DecodeScene(data, size, registry); });
  // Through a memory, as import stores it and the CLI reads it back.
  // Only what import accepts reaches a store: checked first, so that most
  // inputs (refused) cost no database.
  try {
    PerceptualMemory::CheckDocument(collection, data, size);
  } catch (const Error&) {
    return 0;
  }
  // SQLite's in-memory database: the same store code without a file's
  // fsyncs, and a fresh memory for every input.
  std::unique_ptr<PerceptualMemory> memory = OpenMemory("sqlite::memory:");
  // A layer of a scene not stored is refused here, as import refuses it.
  fuzz::RefusedCleanly("", [&] { memory->InsertDocument(collection, data, size); });
  fuzz::RefusedCleanly("", [&] {
    for (const auto& scene : memory->ListScenes()) (void)LoadScene(*memory, scene.id, registry);
  });
  fuzz::RefusedCleanly("", [&] {
    for (const auto& object : memory->ListObjects()) (void)object;
  });
  fuzz::RefusedCleanly("", [&] {
    for (const char* c : collections) {
      memory->ForEachDocument(c, [](const std::uint8_t*, std::size_t) {});
    }
  });
  return 0;
}
