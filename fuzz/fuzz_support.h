#pragma once
// Shared by the fuzz targets: the rule every target enforces, and the
// scratch files the file-based readers need.

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

#include "percas/error.h"

namespace percas::fuzz {

// The rule for hostile input: a percas::Error that names what it read is a
// clean refusal. Anything else — another exception type (std::bad_alloc,
// yaml-cpp's conversions, OpenCV's assertions, std::out_of_range), an error
// without the file in its text — escapes, and the fuzzer reports it as a crash.
template <class F>
void RefusedCleanly(std::string_view must_name, F&& read) {
  try {
    read();
  } catch (const Error& e) {
    const std::string_view message = e.what();
    if (!must_name.empty() && message.find(must_name) == std::string_view::npos) {
      std::fprintf(stderr, "percas error without '%.*s' in it: %s\n", static_cast<int>(must_name.size()),
                   must_name.data(), e.what());
      std::abort();
    }
  }
}

// A directory of this process's own under the temp dir (made once, reused,
// removed when the process exits normally).
const std::string& ScratchDir();
// Writes `size` bytes to ScratchDir()/name and returns the path.
std::string WriteScratch(const std::string& name, const std::uint8_t* data, std::size_t size);
std::string WriteScratch(const std::string& name, std::string_view text);
// Removes every file under ScratchDir()/sub and recreates it empty.
std::string FreshScratchSubdir(const std::string& sub);

// Inputs of several files are their parts joined by kPartSeparator, so that
// a mutation of one part leaves the others readable.
inline constexpr std::string_view kPartSeparator = "\n--8<--\n";
std::vector<std::string_view> SplitParts(const std::uint8_t* data, std::size_t size, std::size_t max_parts);
std::string JoinParts(const std::vector<std::string>& parts);

}  // namespace percas::fuzz
