#pragma once

#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "percas/annotator/annotator_instance.h"
#include "percas/types/type_info.h"

namespace percas {

// The directory libpercas.so was loaded from (empty when unknown).
std::string LibraryDirectory();

// The annotators and feature-structure types one application knows: the
// built-in types plus whatever plugins it loaded. Plugin files are opened
// once per process and never unloaded (their code backs live vtables).
class Registry {
 public:
  Registry();  // with the built-in types, no plugins
  ~Registry();
  Registry(const Registry&) = delete;
  Registry& operator=(const Registry&) = delete;

  // --- plugins ----------------------------------------------------------------
  // The directories searched, in order: each entry of PERCAS_PLUGIN_PATH
  // (colon-separated), then lib/percas/plugins beside libpercas itself.
  static std::vector<std::string> DefaultPluginDirs();
  // Loads every percas_*.so in the directories. A file name found in an
  // earlier directory hides the same name in later ones (like PATH).
  // kThrow stops at the first plugin that cannot be loaded (PluginError);
  // kSkip records it in plugin_failures() and goes on, so that one broken
  // file only matters to a pipeline that needs what it would register.
  enum class OnBrokenPlugin { kThrow, kSkip };
  void LoadPlugins(const std::vector<std::string>& dirs, OnBrokenPlugin on_broken = OnBrokenPlugin::kThrow);
  void LoadDefaultPlugins(OnBrokenPlugin on_broken = OnBrokenPlugin::kThrow) {
    LoadPlugins(DefaultPluginDirs(), on_broken);
  }
  // Loads one plugin file; throws PluginError naming the file when it is not
  // a percas plugin, was built for another ABI, or clashes with a name
  // already registered. Loading the same file twice is a no-op.
  void LoadPlugin(const std::string& path);
  const std::vector<std::string>& loaded_plugins() const noexcept { return loaded_plugins_; }
  // The directories LoadPlugins searched, in order.
  const std::vector<std::string>& searched_dirs() const noexcept { return searched_dirs_; }
  // Plugins skipped under OnBrokenPlugin::kSkip: the error naming each file.
  const std::vector<std::string>& plugin_failures() const noexcept { return plugin_failures_; }
  // Searched directories anyone may write to (their plugins still load).
  const std::vector<std::string>& plugin_warnings() const noexcept { return plugin_warnings_; }

  // --- types ------------------------------------------------------------------
  void AddType(TypeInfo type);  // throws PluginError on a clash, TypeError on a bad declaration
  const TypeInfo* FindType(std::string_view name) const noexcept;
  std::unique_ptr<FeatureStructure> CreateType(std::string_view name) const;  // throws Error
  std::vector<const TypeInfo*> types() const;  // sorted by name

  // --- annotators -------------------------------------------------------------
  void AddAnnotator(AnnotatorFactory factory);  // throws PluginError on a clash
  const AnnotatorFactory* FindAnnotator(std::string_view name) const noexcept;
  // Throws Error listing the closest registered names when unknown.
  const AnnotatorFactory& GetAnnotator(std::string_view name) const;
  std::vector<const AnnotatorDescription*> annotators() const;  // sorted by name

  // "did you mean" suggestions for an unknown annotator name.
  std::vector<std::string> SimilarAnnotatorNames(std::string_view name) const;

 private:
  std::map<std::string, TypeInfo, std::less<>> types_;
  std::map<std::string, AnnotatorFactory, std::less<>> annotators_;
  std::vector<std::string> loaded_plugins_;
  std::vector<std::string> searched_dirs_;
  std::vector<std::string> plugin_failures_;
  std::vector<std::string> plugin_warnings_;
};

}  // namespace percas
