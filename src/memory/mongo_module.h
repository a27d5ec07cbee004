#pragma once

// Internal: the boundary between libpercas and the MongoDB store module.
//
// libmongoc initialises itself when it is loaded (a shared-memory counter
// segment per process, /dev/shm/mongoc-PID, left behind when the process is
// killed and warned about when a later process gets the same PID). So the
// store lives in a module (percas/percas_mongodb.so beside libpercas) that is
// loaded the first time a mongodb:// memory is opened: programs that never
// use MongoDB never load the driver.

#include <cstddef>
#include <memory>
#include <string>

namespace percas {

class PerceptualMemory;

// The module's one entry point, C linkage so that dlsym finds it by name.
// Never throws: an error comes back as its kind and message.
enum class MongoModuleError : int { kNone = 0, kConfig = 1, kIo = 2, kOther = 3 };
extern "C" using OpenMongoMemoryFn = PerceptualMemory* (*)(const char* uri, int read_only, int abi_version,
                                                           int* error_kind, char* message, std::size_t message_size);
inline constexpr const char* kOpenMongoMemorySymbol = "percas_open_mongo_memory";
inline constexpr const char* kMongoModuleFile = "percas/percas_mongodb.so";

// Loads the module once per process (throws ConfigError naming the module
// file when it cannot be loaded) and opens the store.
std::unique_ptr<PerceptualMemory> OpenMongoMemory(const std::string& uri, bool read_only);

}  // namespace percas
