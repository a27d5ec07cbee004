#include "fuzz_support.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>

namespace percas::fuzz {

namespace {

// Removed when the fuzzer exits normally, so repeated runs do not fill the
// disk; a crash leaves it (with the input that crashed) for a post-mortem.
struct ScratchDirectory {
  std::string path;
  pid_t owner = ::getpid();
  ScratchDirectory() {
    const auto base = std::filesystem::temp_directory_path() / ("percas-fuzz-" + std::to_string(owner));
    std::filesystem::create_directories(base);
    path = base.string();
  }
  ~ScratchDirectory() {
    if (::getpid() != owner) return;
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
};

}  // namespace

const std::string& ScratchDir() {
  static const ScratchDirectory dir;
  return dir.path;
}

std::string WriteScratch(const std::string& name, const std::uint8_t* data, std::size_t size) {
  const std::string path = ScratchDir() + "/" + name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  out.close();
  if (!out) {
    std::fprintf(stderr, "fuzz: cannot write %s\n", path.c_str());
    std::abort();
  }
  return path;
}

std::string WriteScratch(const std::string& name, std::string_view text) {
  return WriteScratch(name, reinterpret_cast<const std::uint8_t*>(text.data()), text.size());
}

std::string FreshScratchSubdir(const std::string& sub) {
  const auto dir = std::filesystem::path(ScratchDir()) / sub;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

std::vector<std::string_view> SplitParts(const std::uint8_t* data, std::size_t size, std::size_t max_parts) {
  const std::string_view all(reinterpret_cast<const char*>(data), size);
  std::vector<std::string_view> parts;
  std::size_t at = 0;
  while (parts.size() + 1 < max_parts) {
    const std::size_t next = all.find(kPartSeparator, at);
    if (next == std::string_view::npos) break;
    parts.push_back(all.substr(at, next - at));
    at = next + kPartSeparator.size();
  }
  parts.push_back(all.substr(at));
  while (parts.size() < max_parts) parts.emplace_back();
  return parts;
}

std::string JoinParts(const std::vector<std::string>& parts) {
  std::string out;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (i) out += kPartSeparator;
    out += parts[i];
  }
  return out;
}

}  // namespace percas::fuzz
