#include <dlfcn.h>

#include "mongo_module.h"
#include "percas/error.h"
#include "percas/memory/perceptual_memory.h"
#include "percas/registry.h"
#include "percas/version.h"

namespace percas {
namespace {

struct LoadedModule {
  OpenMongoMemoryFn open = nullptr;
  std::string error;  // why it could not be loaded, when open is null
};

const LoadedModule& Module() {
  static const LoadedModule module = [] {
    LoadedModule m;
    const std::string dir = LibraryDirectory();
    const std::string path = (dir.empty() ? std::string(".") : dir) + "/" + kMongoModuleFile;
    // Never unloaded: the stores it creates keep its code alive.
    void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      const char* why = dlerror();
      m.error = "the MongoDB store module " + path + " cannot be loaded: " + (why ? why : "unknown reason") +
                " (reinstall percas, or use sqlite:PATH)";
      return m;
    }
    m.open = reinterpret_cast<OpenMongoMemoryFn>(dlsym(handle, kOpenMongoMemorySymbol));
    if (!m.open) m.error = "the MongoDB store module " + path + " has no entry point " + kOpenMongoMemorySymbol;
    return m;
  }();
  return module;
}

}  // namespace

std::unique_ptr<PerceptualMemory> OpenMongoMemory(const std::string& uri, bool read_only) {
  const LoadedModule& module = Module();
  if (!module.open) throw ConfigError("memory '" + RedactUri(uri) + "': " + module.error);
  int kind = 0;
  char message[2048] = {};
  PerceptualMemory* memory =
      module.open(uri.c_str(), read_only ? 1 : 0, PERCAS_ABI_VERSION, &kind, message, sizeof message);
  if (memory) return std::unique_ptr<PerceptualMemory>(memory);
  switch (static_cast<MongoModuleError>(kind)) {
    case MongoModuleError::kConfig:
      throw ConfigError(message);
    case MongoModuleError::kIo:
      throw IoError(message);
    default:
      throw Error(message);
  }
}

}  // namespace percas
