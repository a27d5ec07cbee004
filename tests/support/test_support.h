#pragma once

#include <string>
#include <vector>

#include "percas/cas/cas.h"
#include "percas/registry.h"

namespace percas::test {

// A fresh, empty directory under the system temp dir, removed with its
// contents when the test process exits (PERCAS_KEEP_TEST_DIRS=1 keeps it).
std::string TempDir(const std::string& name);
// A database of its own on the MongoDB-compatible server the test run
// started (PERCAS_TEST_MONGODB_URI), or "" when none was started.
std::string TestDatabaseUri(const std::string& name);
// The shared real-data directory, or "" when it is absent (tests then skip).
std::string SharedData(const std::string& relative);
std::string SourceDir();
std::string BinaryDir();
std::string TestPluginPath(const std::string& subdir, const std::string& name);

// A registry with the shipped plugins and the framework test plugin.
std::unique_ptr<Registry> RegistryWithTestPlugins();
// A registry with only PointCounter and the framework test plugin, for tests
// whose messages list every registered annotator.
std::unique_ptr<Registry> MinimalTestRegistry();
std::string ShippedPluginPath(const std::string& name);

// An organized cloud of width × height points on the plane z = depth, with
// every `hole_every`-th point NaN (0: none) and a colour gradient.
PointCloud MakePlaneCloud(int width, int height, float depth, int hole_every = 0);
Cas MakeCas(PointCloud cloud, std::uint64_t index = 0, std::string source = "test");

void WriteTextFile(const std::string& path, const std::string& text);
std::string ReadTextFile(const std::string& path);

struct CommandResult {
  int exit_code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
};
// Runs build/bin/<tool> with arguments through /bin/sh (arguments are quoted).
CommandResult RunTool(const std::string& tool, const std::vector<std::string>& args);
// Runs any program the same way.
CommandResult RunProgram(const std::string& program, const std::vector<std::string>& args);
// The executable `name` on PATH, or "" (tests needing it then skip).
std::string FindOnPath(const std::string& name);

}  // namespace percas::test

// Skips the current test when shared real data is missing.
#define PERCAS_REQUIRE_SHARED(var, relative)                                       \
  const std::string var = ::percas::test::SharedData(relative);                     \
  if (var.empty()) GTEST_SKIP() << "shared data " << relative << " is not present"
