#include "support/test_support.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <random>
#include <sstream>

namespace percas::test {
namespace fs = std::filesystem;

std::string TestDatabaseUri(const std::string& name) {
  const char* base = std::getenv("PERCAS_TEST_MONGODB_URI");
  if (!base || !*base) return "";
  std::string uri = base;
  const auto slash = uri.find('/', uri.find("://") + 3);
  std::mt19937_64 rng(std::random_device{}());
  const std::string db = "percas_" + name + "_" + std::to_string(rng() % 1000000000);
  return (slash == std::string::npos ? uri : uri.substr(0, slash)) + "/" + db;
}

namespace {

// Every run of the suite makes hundreds of directories, some of them hundreds
// of megabytes (databases, rendered scenes); left behind, they filled the
// disk a CI machine shares across runs. They go when the test process exits
// unless PERCAS_KEEP_TEST_DIRS=1 keeps them for a post-mortem.
class DirectoriesRemovedAtExit {
 public:
  void Add(const fs::path& dir) {
    std::lock_guard<std::mutex> lock(mutex_);
    dirs_.push_back(dir);
  }
  ~DirectoriesRemovedAtExit() {
    // A forked child that calls exit() must not take its parent's directories.
    if (getpid() != owner_) return;
    const char* keep = std::getenv("PERCAS_KEEP_TEST_DIRS");
    if (keep && *keep && std::string(keep) != "0") return;
    for (const auto& dir : dirs_) {
      std::error_code ec;
      fs::remove_all(dir, ec);
    }
  }

 private:
  const pid_t owner_ = getpid();
  std::mutex mutex_;
  std::vector<fs::path> dirs_;
};

DirectoriesRemovedAtExit& TempDirs() {
  static DirectoriesRemovedAtExit dirs;
  return dirs;
}

}  // namespace

std::string TempDir(const std::string& name) {
  auto dir = fs::temp_directory_path() / ("percas_test_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  TempDirs().Add(dir);
  return dir.string();
}

std::string SharedData(const std::string& relative) {
  const char* env = std::getenv("PERCAS_SHARED_DATA");
  const fs::path root = env ? fs::path(env) : fs::path(PERCAS_SHARED_DATA_DIR);
  const fs::path path = root / relative;
  std::error_code ec;
  return fs::exists(path, ec) ? path.string() : std::string();
}

std::string SourceDir() { return PERCAS_SOURCE_DIR; }
std::string BinaryDir() { return PERCAS_BINARY_DIR; }

std::string TestPluginPath(const std::string& subdir, const std::string& name) {
  return std::string(PERCAS_TEST_PLUGIN_DIR) + "/" + subdir + "/percas_" + name + ".so";
}

std::unique_ptr<Registry> RegistryWithTestPlugins() {
  auto registry = std::make_unique<Registry>();
  registry->LoadDefaultPlugins();
  registry->LoadPlugin(TestPluginPath("good", "test_annotators"));
  return registry;
}

std::string ShippedPluginPath(const std::string& name) {
  return BinaryDir() + "/lib/percas/plugins/percas_" + name + ".so";
}

std::unique_ptr<Registry> MinimalTestRegistry() {
  auto registry = std::make_unique<Registry>();
  registry->LoadPlugin(ShippedPluginPath("point_counter"));
  registry->LoadPlugin(TestPluginPath("good", "test_annotators"));
  return registry;
}

PointCloud MakePlaneCloud(int width, int height, float depth, int hole_every) {
  PointCloud cloud(width, height);
  auto& colors = cloud.EnableColors();
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const auto i = static_cast<std::size_t>(v) * width + u;
      colors[i] = Rgb{static_cast<std::uint8_t>(u % 256), static_cast<std::uint8_t>(v % 256), 100};
      if (hole_every > 0 && i % static_cast<std::size_t>(hole_every) == 0) continue;
      cloud.positions()[i] = Eigen::Vector3f(0.01f * (u - width / 2), 0.01f * (v - height / 2), depth);
    }
  }
  return cloud;
}

Cas MakeCas(PointCloud cloud, std::uint64_t index, std::string source) {
  Cas cas;
  cas.set_frame_index(index);
  cas.set_source(std::move(source));
  cas.cloud() = std::move(cloud);
  return cas;
}

void WriteTextFile(const std::string& path, const std::string& text) {
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream(path) << text;
}

std::string ReadTextFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

namespace {
std::string ShellQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}
}  // namespace

CommandResult RunTool(const std::string& tool, const std::vector<std::string>& args) {
  return RunProgram(BinaryDir() + "/bin/" + tool, args);
}

std::string FindOnPath(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::string dirs = path ? path : "/usr/bin:/bin";
  for (std::size_t begin = 0; begin <= dirs.size();) {
    const auto end = std::min(dirs.find(':', begin), dirs.size());
    const fs::path candidate = fs::path(dirs.substr(begin, end - begin)) / name;
    if (end > begin && access(candidate.c_str(), X_OK) == 0) return candidate.string();
    begin = end + 1;
  }
  return {};
}

CommandResult RunProgram(const std::string& program, const std::vector<std::string>& args) {
  static int counter = 0;
  const auto dir = fs::temp_directory_path();
  const auto tag = std::to_string(getpid()) + "_" + std::to_string(counter++);
  const auto out_path = (dir / ("percas_cmd_out_" + tag)).string();
  const auto err_path = (dir / ("percas_cmd_err_" + tag)).string();
  std::string command = ShellQuote(program);
  for (const auto& a : args) command += " " + ShellQuote(a);
  command += " >" + ShellQuote(out_path) + " 2>" + ShellQuote(err_path) + " </dev/null";
  const int status = std::system(command.c_str());
  CommandResult result;
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  result.out = ReadTextFile(out_path);
  result.err = ReadTextFile(err_path);
  fs::remove(out_path);
  fs::remove(err_path);
  return result;
}

}  // namespace percas::test
