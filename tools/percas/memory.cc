// percas memory: inspect, export and import a perceptual memory.
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "commands.h"
#include "percas/error.h"
#include "percas/io/file_limits.h"
#include "utc_time.h"
#include "percas/memory/perceptual_memory.h"

namespace percas::cli {
namespace {

std::string Time(std::int64_t ns) { return ns == 0 ? "-" : UtcTime(ns); }

const char* const kCollections[] = {"scenes", "scene_layers", "objects"};

// Writes every document import would take back; one that cannot be read
// (damaged on disk, written by hand) is named, left out, and fails the
// command after the rest are written, so that nothing readable is lost.
int Export(const PerceptualMemory& memory, const std::string& directory) {
  std::error_code ec;
  std::filesystem::create_directories(directory, ec);
  if (ec) throw IoError(directory + ": cannot create: " + ec.message());
  std::size_t unreadable = 0;
  for (const char* collection : kCollections) {
    const std::string path = (std::filesystem::path(directory) / (std::string(collection) + ".bson")).string();
    std::ofstream out(path, std::ios::binary);
    if (!out) throw IoError(path + ": cannot open for writing");
    std::size_t count = 0, index = 0;
    memory.ForEachDocument(collection, [&](const std::uint8_t* data, std::size_t size) {
      const std::size_t this_index = index++;
      try {
        PerceptualMemory::CheckDocument(collection, data, size);
      } catch (const Error& e) {
        std::fprintf(stderr, "percas: %s: %s document %zu (%zu bytes) cannot be read and is not exported: %s\n",
                     memory.uri().c_str(), collection, this_index, size, e.what());
        ++unreadable;
        return;
      }
      out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
      ++count;
    });
    out.close();
    if (!out) throw IoError(path + ": write failed");
    std::printf("%s: %zu documents\n", path.c_str(), count);
  }
  if (unreadable > 0) {
    std::fprintf(stderr, "percas: %zu unreadable documents were left out of the export; the others are written\n",
                 unreadable);
    return kExitFailure;
  }
  return kExitOk;
}

int Import(PerceptualMemory& memory, const std::string& directory) {
  if (!std::filesystem::is_directory(directory)) throw IoError(directory + ": no such directory");
  for (const char* collection : kCollections) {
    const std::string path = (std::filesystem::path(directory) / (std::string(collection) + ".bson")).string();
    if (!std::filesystem::exists(path)) continue;
    // One document at a time: a dump holds a memory's every scene.
    std::ifstream in(path, std::ios::binary);
    if (!in) throw IoError(path + ": cannot open");
    const std::uint64_t file_size = std::filesystem::file_size(path);
    std::vector<std::uint8_t> document;
    std::uint64_t offset = 0;
    std::size_t count = 0;
    while (offset < file_size) {
      if (file_size - offset < 5) throw IoError(path + ": truncated document at byte " + std::to_string(offset));
      std::uint8_t prefix[4];
      if (!in.read(reinterpret_cast<char*>(prefix), 4)) throw IoError(path + ": read failed at byte " + std::to_string(offset));
      const std::uint32_t length = static_cast<std::uint32_t>(prefix[0]) | static_cast<std::uint32_t>(prefix[1]) << 8 |
                                   static_cast<std::uint32_t>(prefix[2]) << 16 |
                                   static_cast<std::uint32_t>(prefix[3]) << 24;  // BSON lengths are little-endian
      if (length < 5 || length > file_size - offset) {
        throw IoError(path + ": document at byte " + std::to_string(offset) + " claims " + std::to_string(length) +
                      " bytes; the file is truncated or not BSON");
      }
      if (length > kMaxDocumentBytes) {
        throw IoError(path + ": document at byte " + std::to_string(offset) + " claims " + ByteSize(length) +
                      ", more than the " + ByteSize(kMaxDocumentBytes) + " limit for one document (" +
                      std::to_string(count) + " documents before it were imported)");
      }
      document.resize(length);
      std::memcpy(document.data(), prefix, 4);
      if (!in.read(reinterpret_cast<char*>(document.data() + 4), static_cast<std::streamsize>(length - 4))) {
        throw IoError(path + ": read failed at byte " + std::to_string(offset));
      }
      try {
        memory.InsertDocument(collection, document.data(), length);
      } catch (const Error& e) {
        throw IoError(path + ": document " + std::to_string(count) + " (byte " + std::to_string(offset) +
                      "): " + e.what() + " (" + std::to_string(count) + " documents before it were imported)");
      }
      offset += length;
      ++count;
    }
    std::printf("%s: %zu documents imported\n", path.c_str(), count);
  }
  return kExitOk;
}

}  // namespace

int Memory(const Registry& registry, const MemoryArguments& args) {
  if (args.action == "import") {
    std::error_code ec;
    if (!std::filesystem::is_directory(args.directory, ec)) {
      throw IoError(args.directory + ": no such directory to import (nothing was created)");
    }
  }
  // Only import writes; the other actions must not create or change a memory.
  auto memory = OpenMemory(args.uri, args.action == "import" ? MemoryAccess::kReadWrite : MemoryAccess::kReadOnly);
  if (args.action == "stats") {
    const MemoryStats s = memory->Stats();
    std::printf("memory   %s\nscenes   %lld (%.1f MB)\nobjects  %lld\nfrom     %s\nto       %s\n",
                memory->uri().c_str(), static_cast<long long>(s.scenes), static_cast<double>(s.scene_bytes) / 1e6,
                static_cast<long long>(s.objects), Time(s.first_ns).c_str(), Time(s.last_ns).c_str());
    return kExitOk;
  }
  if (args.action == "ls") {
    if (args.objects) {
      std::printf("%-24s %-9s %-24s %-24s\n", "identity", "state", "first seen", "last seen");
      for (const auto& o : memory->ListObjects()) {
        std::printf("%-24s %-9s %-24s %-24s\n", o.id.c_str(), o.state.c_str(), Time(o.first_seen_ns).c_str(),
                    Time(o.last_seen_ns).c_str());
      }
      return kExitOk;
    }
    std::printf("%-24s %-24s %6s %5s %9s  %s\n", "scene", "time", "frame", "hyps", "bytes", "source");
    for (const auto& s : memory->ListScenes()) {
      std::printf("%-24s %-24s %6llu %5lld %9lld  %s\n", s.id.c_str(), Time(s.time_ns).c_str(),
                  static_cast<unsigned long long>(s.frame_index), static_cast<long long>(s.hypotheses),
                  static_cast<long long>(s.bytes), s.source.c_str());
    }
    return kExitOk;
  }
  if (args.action == "show") {
    for (const auto& o : memory->ListObjects()) {
      if (o.id == args.id) {
        std::cout << BsonToJson(o.document.data(), o.document.size()) << "\n";
        return kExitOk;
      }
    }
    const auto doc = memory->LoadSceneDocument(args.id);
    (void)LoadScene(*memory, args.id, registry);  // checks that it decodes
    std::cout << BsonToJson(doc.data(), doc.size()) << "\n";
    return kExitOk;
  }
  if (args.action == "export") return Export(*memory, args.directory);
  if (args.action == "import") return Import(*memory, args.directory);
  throw ConfigError("memory: unknown action '" + args.action + "'");
}

}  // namespace percas::cli
