#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>

#include "percas/error.h"
#include "percas/pipeline/pipeline_loader.h"
#include "percas/registry.h"
#include "percas/testing/annotator_runner.h"
#include "percas/version.h"
#include "support/test_support.h"

namespace percas {
namespace {

std::string LoadError(Registry& registry, const std::string& path) {
  try {
    registry.LoadPlugin(path);
  } catch (const PluginError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(PluginLoading, DefaultSearchFindsShippedPluginBesideLibpercas) {
  Registry registry;
  registry.LoadDefaultPlugins();
  const AnnotatorFactory* counter = registry.FindAnnotator("PointCounter");
  ASSERT_NE(counter, nullptr);
  EXPECT_NE(counter->description.origin.find("percas/plugins/percas_point_counter.so"), std::string::npos)
      << counter->description.origin;
  ASSERT_NE(registry.FindType("example.PointCount"), nullptr);  // plugin-registered type
  EXPECT_EQ(registry.FindType("example.PointCount")->origin, counter->description.origin);
  EXPECT_NE(std::find(registry.loaded_plugins().begin(), registry.loaded_plugins().end(),
                      counter->description.origin),
            registry.loaded_plugins().end());
}

TEST(PluginLoading, PluginPathIsSearchedFirstAndHidesSameFileName) {
  setenv("PERCAS_PLUGIN_PATH", (std::string(PERCAS_TEST_PLUGIN_DIR) + "/good:/nonexistent").c_str(), 1);
  const auto dirs = Registry::DefaultPluginDirs();
  unsetenv("PERCAS_PLUGIN_PATH");
  ASSERT_EQ(dirs.size(), 3u);
  EXPECT_EQ(dirs[0], std::string(PERCAS_TEST_PLUGIN_DIR) + "/good");
  EXPECT_EQ(dirs[1], "/nonexistent");
  Registry registry;
  registry.LoadPlugins(dirs);  // absent directories are skipped, like PATH entries
  EXPECT_NE(registry.FindAnnotator("Thrower"), nullptr);
  EXPECT_NE(registry.FindAnnotator("PointCounter"), nullptr);
}

TEST(PluginLoading, LoadingTheSameFileTwiceIsANoOp) {
  Registry registry;
  registry.LoadPlugin(test::TestPluginPath("good", "test_annotators"));
  registry.LoadPlugin(test::TestPluginPath("good", "test_annotators"));
  EXPECT_EQ(registry.loaded_plugins().size(), 1u);
}

TEST(PluginLoading, DuplicateNameNamesBothFiles) {
  Registry registry;
  const auto a = test::TestPluginPath("twins", "twin_a");
  const auto b = test::TestPluginPath("twins", "twin_b");
  registry.LoadPlugin(a);
  EXPECT_EQ(LoadError(registry, b), "annotator 'Twin' is registered by both " + a + " and " + b);
  EXPECT_EQ(registry.FindAnnotator("Twin")->description.origin, a);  // the first one stays
}

TEST(PluginLoading, DuplicateFoundWhileScanningADirectory) {
  Registry registry;
  try {
    registry.LoadPlugins({std::string(PERCAS_TEST_PLUGIN_DIR) + "/twins"});
    FAIL();
  } catch (const PluginError& e) {
    EXPECT_NE(std::string(e.what()).find("percas_twin_a.so and "), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("percas_twin_b.so"), std::string::npos) << e.what();
  }
}

TEST(PluginLoading, WrongAbiIsRefusedBeforeAnyCodeRuns) {
  Registry registry;
  const auto path = test::TestPluginPath("abi", "wrong_abi");
  const auto message = LoadError(registry, path);
  EXPECT_NE(message.find("plugin " + path + " was built against percas ABI 999"), std::string::npos)
      << message;
  EXPECT_NE(message.find("this libpercas is ABI " + std::to_string(PERCAS_ABI_VERSION)), std::string::npos)
      << message;
  EXPECT_EQ(registry.FindAnnotator("Twin"), nullptr);
}

TEST(PluginLoading, ForeignSharedObjectIsNotAPlugin) {
  Registry registry;
  const auto message = LoadError(registry, test::TestPluginPath("foreign", "not_a_plugin"));
  EXPECT_NE(message.find("is not a percas plugin"), std::string::npos) << message;
}

// A plugin cut short (an interrupted copy, a full disk) would crash dlopen
// with SIGBUS: it is refused from its ELF headers first.
TEST(PluginLoading, TruncatedOrNonElfFilesAreRefusedBeforeDlopen) {
  const std::string dir = test::TempDir("plugin_truncated");
  const std::string whole = test::ShippedPluginPath("point_counter");
  const std::string cut = dir + "/percas_point_counter.so";
  std::filesystem::copy_file(whole, cut);
  std::filesystem::resize_file(cut, std::filesystem::file_size(whole) / 2);
  Registry registry;
  const std::string message = LoadError(registry, cut);
  EXPECT_NE(message.find("plugin " + std::filesystem::canonical(cut).string() + " is truncated ("), std::string::npos)
      << message;
  test::WriteTextFile(dir + "/percas_text.so", "#!/bin/sh\necho not a library\n");
  EXPECT_NE(LoadError(registry, dir + "/percas_text.so").find("cannot be loaded: not an ELF shared object"),
            std::string::npos);
  // In a directory scan they are skipped with the reason, and the rest loads.
  Registry scanning;
  scanning.LoadPlugins({dir}, Registry::OnBrokenPlugin::kSkip);
  EXPECT_EQ(scanning.plugin_failures().size(), 2u);
  EXPECT_TRUE(scanning.annotators().empty());
}

TEST(PluginLoading, AWorldWritablePluginDirectoryIsWarnedAbout) {
  const std::string dir = test::TempDir("plugin_world_writable");
  std::filesystem::permissions(dir, std::filesystem::perms::all);
  Registry registry;
  registry.LoadPlugins({dir});
  ASSERT_EQ(registry.plugin_warnings().size(), 1u);
  EXPECT_EQ(registry.plugin_warnings()[0],
            "plugin directory " + dir + " is writable by every user: any of them can put code there that percas runs");
  std::filesystem::permissions(dir, std::filesystem::perms::owner_all);
  Registry private_dir;
  private_dir.LoadPlugins({dir});
  EXPECT_TRUE(private_dir.plugin_warnings().empty());
}

TEST(PluginLoading, MissingFileAndBadDefaultsAreClearErrors) {
  Registry registry;
  EXPECT_NE(LoadError(registry, "/no/such/percas_x.so").find("plugin /no/such/percas_x.so: "),
            std::string::npos);
  const auto message = LoadError(registry, test::TestPluginPath("bad", "bad_default"));
  EXPECT_NE(message.find("annotator BadDefault: the default of 'ratio' is 2, above the maximum 1"),
            std::string::npos)
      << message;
  EXPECT_EQ(registry.FindAnnotator("BadDefault"), nullptr);
}

TEST(PluginLoading, UnknownAnnotatorSuggestsCloseNames) {
  auto registry = test::MinimalTestRegistry();
  try {
    registry->GetAnnotator("PointCountr");
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "unknown annotator 'PointCountr'; did you mean PointCounter?");
  }
  try {
    registry->GetAnnotator("Zzzzzzzzzzzzzz");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("known annotators: MakesNormals NeedsMarker NeedsNormals "
                                         "PointCounter Recorder ServiceProbe Thrower UndeclaredReader UndeclaredWriter"),
              std::string::npos)
        << e.what();
  }
}

TEST(PluginLoading, NoPluginsLoadedSaysWhereToLook) {
  Registry registry;  // built-in types only
  try {
    registry.GetAnnotator("PointCounter");
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "unknown annotator 'PointCounter'; no annotators are registered (are "
                           "plugins on PERCAS_PLUGIN_PATH?)");
  }
}

TEST(PluginBoundary, ExceptionInProcessBecomesAStatusNamingIt) {
  auto registry = test::RegistryWithTestPlugins();
  testing::AnnotatorRunner runner(*registry, "Thrower", "{throw_on_frame: 1}");
  Cas ok = test::MakeCas(test::MakePlaneCloud(4, 4, 1.f), 0);
  EXPECT_TRUE(runner.Process(ok).ok());
  Cas bad = test::MakeCas(test::MakePlaneCloud(4, 4, 1.f), 1);
  const Status status = runner.Process(bad);
  EXPECT_EQ(status.code(), Status::Code::kError);
  EXPECT_EQ(status.message(), "exception in Process: boom on purpose");
}

TEST(PluginBoundary, NonStandardExceptionIsCaughtToo) {
  auto registry = test::RegistryWithTestPlugins();
  testing::AnnotatorRunner runner(*registry, "Thrower", "{mode: non_std}");
  Cas cas = test::MakeCas(test::MakePlaneCloud(4, 4, 1.f));
  EXPECT_EQ(runner.Process(cas).message(),
            "exception in Process: unknown exception (not derived from std::exception)");
}

TEST(PluginBoundary, ExceptionInOpenIsReported) {
  auto registry = test::RegistryWithTestPlugins();
  testing::AnnotatorRunner runner(*registry, "Thrower", "{fail_open: true}");
  Cas cas = test::MakeCas(test::MakePlaneCloud(4, 4, 1.f));
  EXPECT_EQ(runner.Process(cas).message(), "exception in Open: cannot open the device");
}

}  // namespace
}  // namespace percas
