// The entry point of the MongoDB store module (see mongo_module.h).

#include <cstdio>
#include <exception>

#include "mongo_memory.h"
#include "mongo_module.h"
#include "percas/error.h"
#include "percas/version.h"

namespace {

void Report(percas::MongoModuleError kind, const char* text, int* error_kind, char* message, std::size_t size) {
  *error_kind = static_cast<int>(kind);
  if (size > 0) std::snprintf(message, size, "%s", text);
}

}  // namespace

extern "C" __attribute__((visibility("default"))) percas::PerceptualMemory* percas_open_mongo_memory(
    const char* uri, int read_only, int abi_version, int* error_kind, char* message, std::size_t message_size) {
  using percas::MongoModuleError;
  *error_kind = static_cast<int>(MongoModuleError::kNone);
  if (abi_version != PERCAS_ABI_VERSION) {
    char text[160];
    std::snprintf(text, sizeof text, "the MongoDB store module was built for percas ABI %d, this percas is ABI %d",
                  PERCAS_ABI_VERSION, abi_version);
    Report(MongoModuleError::kConfig, text, error_kind, message, message_size);
    return nullptr;
  }
  try {
    return new percas::MongoMemory(uri, read_only != 0);
  } catch (const percas::ConfigError& e) {
    Report(MongoModuleError::kConfig, e.what(), error_kind, message, message_size);
  } catch (const percas::IoError& e) {
    Report(MongoModuleError::kIo, e.what(), error_kind, message, message_size);
  } catch (const std::exception& e) {
    Report(MongoModuleError::kOther, e.what(), error_kind, message, message_size);
  } catch (...) {
    Report(MongoModuleError::kOther, "unknown error in the MongoDB store module", error_kind, message, message_size);
  }
  return nullptr;
}
