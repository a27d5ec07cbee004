#include "support/test_support.h"
#include <filesystem>
namespace percas::test {
std::string TempDir(const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() / ("percas_test_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}
}
