// A driver for the fuzz targets without libFuzzer (GCC builds, CI): runs
// every seed, then a fixed number of mutations of them, from a fixed seed so
// that a failure is repeatable. It is not coverage-guided — scripts/fuzz.sh
// runs the real libFuzzer for that — but it keeps every target building and
// running, and its mutations are the ones that broke percas before: numbers
// in headers swapped for hostile values, truncation, bit flips, splices.
//
//   <target> [--runs N] [--seed S] [--max-len BYTES] CORPUS_DIR_OR_FILE...
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <csignal>
#include <fcntl.h>
#include <unistd.h>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

using Bytes = std::vector<std::uint8_t>;

// The input being run, written to ./crash-<target>.bin when it kills the
// process, so that the failure can be replayed: `<target> crash-<target>.bin`.
const Bytes* g_current = nullptr;
char g_crash_path[512] = "crash-input.bin";

extern "C" void WriteCrashInput(int signal) {
  if (g_current) {
    const int fd = ::open(g_crash_path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      (void)!::write(fd, g_current->data(), g_current->size());
      ::close(fd);
      const char note[] = "fuzz: the failing input is in ";
      (void)!::write(2, note, sizeof note - 1);
      (void)!::write(2, g_crash_path, std::strlen(g_crash_path));
      (void)!::write(2, "\n", 1);
    }
  }
  std::signal(signal, SIG_DFL);
  std::raise(signal);
}

Bytes ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// Values that broke parsers: signs, zero, the edges of 8/16/32/64-bit
// integers, exponents, non-finite floats, fractions.
const char* const kHostileNumbers[] = {"-1", "0", "1", "-4", "255", "256", "65535", "65536", "2147483647",
                                       "2147483648", "4294967295", "4294967297", "18446744073709551615",
                                       "100000", "1e10", "-1e308", "1e400", "nan", ".nan", "inf", "-inf",
                                       "640.7", "0x10", "+3", "00000000000000000007", ""};

class Mutator {
 public:
  explicit Mutator(std::uint64_t seed) : rng_(seed) {}

  Bytes Mutate(const std::vector<Bytes>& seeds, std::size_t max_len) {
    Bytes b = seeds[Pick(seeds.size())];
    const int rounds = 1 + static_cast<int>(Pick(4));
    for (int i = 0; i < rounds; ++i) MutateOnce(b, seeds);
    if (b.size() > max_len) b.resize(max_len);
    return b;
  }

 private:
  std::size_t Pick(std::size_t n) { return n ? std::uniform_int_distribution<std::size_t>(0, n - 1)(rng_) : 0; }

  void MutateOnce(Bytes& b, const std::vector<Bytes>& seeds) {
    switch (Pick(9)) {
      case 0:
      case 1:
        ReplaceNumber(b);
        break;
      case 2:  // truncate
        if (!b.empty()) b.resize(Pick(b.size()));
        break;
      case 3:  // flip a bit
        if (!b.empty()) b[Pick(b.size())] ^= static_cast<std::uint8_t>(1u << Pick(8));
        break;
      case 4:  // a random byte, often one of the structural ones
        if (!b.empty()) {
          const char special[] = {'\n', ' ', '\0', ':', '-', '[', '{', '\xff', '"', '#'};
          b[Pick(b.size())] = Pick(2) ? static_cast<std::uint8_t>(special[Pick(sizeof special)])
                                      : static_cast<std::uint8_t>(Pick(256));
        }
        break;
      case 5: {  // delete a range
        if (b.empty()) break;
        const std::size_t at = Pick(b.size());
        const std::size_t n = std::min(b.size() - at, 1 + Pick(64));
        b.erase(b.begin() + static_cast<std::ptrdiff_t>(at), b.begin() + static_cast<std::ptrdiff_t>(at + n));
        break;
      }
      case 6: {  // duplicate a range (longer data than a header says)
        if (b.empty()) break;
        const std::size_t at = Pick(b.size());
        const std::size_t n = std::min(b.size() - at, 1 + Pick(4096));
        const Bytes chunk(b.begin() + static_cast<std::ptrdiff_t>(at), b.begin() + static_cast<std::ptrdiff_t>(at + n));
        b.insert(b.begin() + static_cast<std::ptrdiff_t>(Pick(b.size() + 1)), chunk.begin(), chunk.end());
        break;
      }
      case 7: {  // splice: the head of this input, the tail of another
        const Bytes& other = seeds[Pick(seeds.size())];
        if (b.empty() || other.empty()) break;
        b.resize(Pick(b.size()));
        const std::size_t from = Pick(other.size());
        b.insert(b.end(), other.begin() + static_cast<std::ptrdiff_t>(from), other.end());
        break;
      }
      default: {  // overwrite a little-endian 32-bit word (binary lengths, BSON sizes)
        if (b.size() < 4) break;
        const std::uint32_t words[] = {0, 1, 4, 5, 0x7fffffff, 0x80000000u, 0xffffffffu, 0x10000, 16u << 20};
        const std::uint32_t w = words[Pick(std::size(words))];
        std::memcpy(b.data() + Pick(b.size() - 3), &w, 4);
        break;
      }
    }
  }

  // Swaps one decimal number in the text for a hostile one.
  void ReplaceNumber(Bytes& b) {
    std::vector<std::pair<std::size_t, std::size_t>> numbers;  // [begin, end)
    for (std::size_t i = 0; i < b.size() && numbers.size() < 4096;) {
      if (std::isdigit(b[i])) {
        std::size_t j = i;
        while (j < b.size() && (std::isdigit(b[j]) || b[j] == '.' || b[j] == 'e' || b[j] == '-')) ++j;
        numbers.emplace_back(i, j);
        i = j;
      } else {
        ++i;
      }
    }
    if (numbers.empty()) return;
    const auto [begin, end] = numbers[Pick(numbers.size())];
    const std::string value = kHostileNumbers[Pick(std::size(kHostileNumbers))];
    b.erase(b.begin() + static_cast<std::ptrdiff_t>(begin), b.begin() + static_cast<std::ptrdiff_t>(end));
    b.insert(b.begin() + static_cast<std::ptrdiff_t>(begin), value.begin(), value.end());
  }

  std::mt19937_64 rng_;
};

}  // namespace

int main(int argc, char** argv) {
  std::size_t runs = 10000, max_len = 1 << 20;
  std::uint64_t seed = 1;
  std::vector<std::filesystem::path> inputs;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if ((arg == "--runs" || arg == "--seed" || arg == "--max-len") && i + 1 < argc) {
      const unsigned long long v = std::strtoull(argv[++i], nullptr, 10);
      (arg == "--runs" ? runs : arg == "--max-len" ? max_len : seed) = static_cast<std::size_t>(v);
    } else if (arg.rfind("--", 0) == 0) {
      std::fprintf(stderr, "usage: %s [--runs N] [--seed S] [--max-len BYTES] CORPUS...\n", argv[0]);
      return 2;
    } else {
      inputs.emplace_back(arg);
    }
  }
  std::vector<Bytes> seeds;
  for (const auto& input : inputs) {
    if (std::filesystem::is_directory(input)) {
      std::vector<std::filesystem::path> files;
      for (const auto& e : std::filesystem::directory_iterator(input)) {
        if (e.is_regular_file()) files.push_back(e.path());
      }
      std::sort(files.begin(), files.end());  // a fixed order, so that a seed repeats
      for (const auto& f : files) seeds.push_back(ReadFile(f));
    } else if (std::filesystem::is_regular_file(input)) {
      seeds.push_back(ReadFile(input));
    } else {
      std::fprintf(stderr, "%s: no such corpus file or directory\n", input.c_str());
      return 2;
    }
  }
  if (seeds.empty()) {
    std::fprintf(stderr, "no seed inputs given (a corpus directory with at least one file)\n");
    return 2;
  }
  std::snprintf(g_crash_path, sizeof g_crash_path, "crash-%s.bin", std::filesystem::path(argv[0]).filename().c_str());
  for (const int s : {SIGABRT, SIGSEGV, SIGBUS, SIGFPE, SIGILL}) std::signal(s, WriteCrashInput);
  const auto start = std::chrono::steady_clock::now();
  for (const auto& s : seeds) {
    g_current = &s;
    LLVMFuzzerTestOneInput(s.data(), s.size());
  }
  Mutator mutator(seed);
  for (std::size_t i = 0; i < runs; ++i) {
    const Bytes input = mutator.Mutate(seeds, max_len);
    g_current = &input;
    LLVMFuzzerTestOneInput(input.data(), input.size());
  }
  g_current = nullptr;
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("%s: %zu seeds and %zu mutations, no crash, %.1f s (%.0f inputs/s)\n",
              std::filesystem::path(argv[0]).filename().c_str(), seeds.size(), runs, seconds,
              static_cast<double>(seeds.size() + runs) / seconds);
  return 0;
}
