#include "percas/registry.h"

#include <dlfcn.h>
#include <elf.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>

#include "percas/error.h"
#include "percas/plugin_registrar.h"
#include "percas/types/type_catalogue.h"
#include "percas/typesystem/builtin_types.h"
#include "percas/version.h"

namespace percas {
namespace fs = std::filesystem;
namespace {

bool IsIdentifier(std::string_view name) {
  if (name.empty() || !std::isalpha(static_cast<unsigned char>(name[0]))) return false;
  return std::all_of(name.begin(), name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
  });
}

std::size_t EditDistance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      const bool same = std::tolower(static_cast<unsigned char>(a[i - 1])) ==
                        std::tolower(static_cast<unsigned char>(b[j - 1]));
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (same ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

void CheckDescription(const AnnotatorDescription& d) {
  if (!IsIdentifier(d.name)) {
    throw PluginError(d.origin + ": annotator name '" + d.name +
                      "' must start with a letter and hold only letters, digits and '_'");
  }
  std::set<std::string> names;
  for (const auto& p : d.params) {
    if (!IsIdentifier(p.name)) {
      throw PluginError(d.origin + ": annotator " + d.name + ": parameter name '" + p.name +
                        "' is not an identifier");
    }
    if (!names.insert(p.name).second) {
      throw PluginError(d.origin + ": annotator " + d.name + " declares parameter '" + p.name +
                        "' twice");
    }
    const auto why = CheckParamValue(p, p.default_value);
    if (!why.empty()) {
      throw PluginError(d.origin + ": annotator " + d.name + ": the default of '" + p.name + "' " +
                        why);
    }
  }
}

// dlopen maps a shared object's segments as its headers say; a file cut
// short (a copy interrupted, a full disk) then faults with SIGBUS on first
// touch instead of failing. So the ELF header, the program headers and every
// loaded segment are checked against the file's size first.
void CheckElfFile(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  std::error_code ec;
  const auto size = fs::file_size(file, ec);
  if (!in || ec) throw PluginError("plugin " + file + ": cannot be read");
  Elf64_Ehdr header{};
  if (!in.read(reinterpret_cast<char*>(&header), sizeof header) ||
      std::memcmp(header.e_ident, ELFMAG, SELFMAG) != 0) {
    throw PluginError("plugin " + file + " cannot be loaded: not an ELF shared object");
  }
  if (header.e_ident[EI_CLASS] != ELFCLASS64 || header.e_phentsize != sizeof(Elf64_Phdr)) {
    throw PluginError("plugin " + file + " cannot be loaded: not a 64-bit ELF shared object");
  }
  const auto truncated = [&](const std::string& what) {
    throw PluginError("plugin " + file + " is truncated (" + std::to_string(size) + " bytes, but its " + what +
                      " reach beyond them); reinstall or rebuild it");
  };
  if (header.e_phoff + std::uint64_t{header.e_phnum} * sizeof(Elf64_Phdr) > size) truncated("program headers");
  if (header.e_shoff + std::uint64_t{header.e_shnum} * header.e_shentsize > size) truncated("section headers");
  in.seekg(static_cast<std::streamoff>(header.e_phoff));
  for (int i = 0; i < header.e_phnum; ++i) {
    Elf64_Phdr segment{};
    if (!in.read(reinterpret_cast<char*>(&segment), sizeof segment)) truncated("program headers");
    if (segment.p_type == PT_LOAD && segment.p_offset + segment.p_filesz > size) truncated("loaded segments");
  }
}

}  // namespace

std::string LibraryDirectory() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&LibraryAbiVersion), &info) == 0 || !info.dli_fname) return {};
  std::error_code ec;
  auto path = fs::canonical(info.dli_fname, ec);
  return ec ? std::string() : path.parent_path().string();
}

Registry::Registry() { RegisterBuiltinTypes(*this); }
Registry::~Registry() = default;

std::vector<std::string> Registry::DefaultPluginDirs() {
  std::vector<std::string> dirs;
  if (const char* env = std::getenv("PERCAS_PLUGIN_PATH")) {
    std::string_view rest(env);
    while (!rest.empty()) {
      const auto colon = rest.find(':');
      auto entry = rest.substr(0, colon);
      if (!entry.empty()) dirs.emplace_back(entry);
      if (colon == std::string_view::npos) break;
      rest.remove_prefix(colon + 1);
    }
  }
  const auto lib = LibraryDirectory();
  if (!lib.empty()) dirs.push_back(lib + "/percas/plugins");
  return dirs;
}

void Registry::LoadPlugins(const std::vector<std::string>& dirs, OnBrokenPlugin on_broken) {
  std::set<std::string> seen_names;
  for (const auto& dir : dirs) {
    if (std::find(searched_dirs_.begin(), searched_dirs_.end(), dir) == searched_dirs_.end()) {
      searched_dirs_.push_back(dir);
    }
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) continue;  // search path entries may be absent, like PATH
    // Plugins run their code when loaded, before any validation: a directory
    // anyone may write to lets anyone run code in percas.
    const auto perms = fs::status(dir, ec).permissions();
    if (!ec && (perms & fs::perms::others_write) != fs::perms::none) {
      plugin_warnings_.push_back("plugin directory " + dir +
                                 " is writable by every user: any of them can put code there that percas runs");
    }
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(dir, ec)) {
      const auto name = entry.path().filename().string();
      if (entry.is_regular_file() && name.rfind("percas_", 0) == 0 && entry.path().extension() == ".so") {
        files.push_back(entry.path());
      }
    }
    std::sort(files.begin(), files.end());
    for (const auto& file : files) {
      if (!seen_names.insert(file.filename().string()).second) continue;
      if (on_broken == OnBrokenPlugin::kThrow) {
        LoadPlugin(file.string());
        continue;
      }
      try {
        LoadPlugin(file.string());
      } catch (const PluginError& e) {
        plugin_failures_.emplace_back(e.what());
      }
    }
  }
}

void Registry::LoadPlugin(const std::string& path) {
  std::error_code ec;
  const auto canonical = fs::canonical(path, ec);
  if (ec) throw PluginError("plugin " + path + ": " + ec.message());
  const std::string file = canonical.string();
  if (std::find(loaded_plugins_.begin(), loaded_plugins_.end(), file) != loaded_plugins_.end()) {
    return;
  }

  CheckElfFile(file);
  // Never dlclose'd: the registry's factories and every instance's vtable
  // live in the plugin's code.
  void* handle = dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) throw PluginError("plugin " + file + " cannot be loaded: " + dlerror());

  using AbiFn = int (*)();
  using VersionFn = const char* (*)();
  using RegisterFn = int (*)(PluginRegistrar*, char*, std::size_t);
  auto abi = reinterpret_cast<AbiFn>(dlsym(handle, "percas_plugin_abi_version"));
  auto version = reinterpret_cast<VersionFn>(dlsym(handle, "percas_plugin_percas_version"));
  auto register_fn = reinterpret_cast<RegisterFn>(dlsym(handle, "percas_plugin_register"));
  if (!abi || !register_fn) {
    throw PluginError("plugin " + file +
                      " is not a percas plugin: it has no percas_plugin_abi_version / "
                      "percas_plugin_register (build it with percas_add_plugin)");
  }
  if (abi() == -1) {
    throw PluginError("plugin " + file + " was compiled from sources that saw different percas headers "
                      "(their ABI numbers differ); rebuild all of it against this version");
  }
  if (abi() != PERCAS_ABI_VERSION) {
    throw PluginError("plugin " + file + " was built against percas ABI " + std::to_string(abi()) +
                      (version ? std::string(" (percas ") + version() + ")" : std::string()) +
                      " but this libpercas is ABI " + std::to_string(PERCAS_ABI_VERSION) + " (" +
                      PERCAS_VERSION_STRING + "); rebuild the plugin against this version");
  }

  PluginRegistrar registrar(file);
  char error[1024] = {0};
  if (register_fn(&registrar, error, sizeof error) != 0) {
    throw PluginError("plugin " + file + " failed to register: " + error);
  }

  // Check everything before adding anything, so a bad plugin leaves the
  // registry as it was.
  std::set<std::string> type_names;
  for (const auto& t : registrar.types()) {
    try {
      CheckTypeDeclaration(t);
    } catch (const TypeError& e) {
      throw PluginError("plugin " + file + ": " + e.what());
    }
    if (auto it = types_.find(t.name); it != types_.end()) {
      throw PluginError("type '" + t.name + "' is registered by both " + it->second.origin +
                        " and " + file);
    }
    if (!type_names.insert(t.name).second) {
      throw PluginError("plugin " + file + " registers type '" + t.name + "' twice");
    }
  }
  std::set<std::string> annotator_names;
  for (const auto& a : registrar.annotators()) {
    CheckDescription(a.description);
    const auto& name = a.description.name;
    if (auto it = annotators_.find(name); it != annotators_.end()) {
      throw PluginError("annotator '" + name + "' is registered by both " +
                        it->second.description.origin + " and " + file);
    }
    if (!annotator_names.insert(name).second) {
      throw PluginError("plugin " + file + " registers annotator '" + name + "' twice");
    }
  }
  for (auto& t : registrar.types()) types_.emplace(t.name, std::move(t));
  for (auto& a : registrar.annotators()) annotators_.emplace(a.description.name, std::move(a));
  loaded_plugins_.push_back(file);
}

void Registry::AddType(TypeInfo type) {
  CheckTypeDeclaration(type);
  if (auto it = types_.find(type.name); it != types_.end()) {
    throw PluginError("type '" + type.name + "' is registered by both " + it->second.origin +
                      " and " + type.origin);
  }
  std::string name = type.name;
  types_.emplace(std::move(name), std::move(type));
}

const TypeInfo* Registry::FindType(std::string_view name) const noexcept {
  auto it = types_.find(name);
  return it == types_.end() ? nullptr : &it->second;
}

std::unique_ptr<FeatureStructure> Registry::CreateType(std::string_view name) const {
  const auto* type = FindType(name);
  if (!type) throw Error("unknown feature structure type '" + std::string(name) + "'");
  return type->create();
}

std::vector<const TypeInfo*> Registry::types() const {
  std::vector<const TypeInfo*> out;
  for (const auto& [name, type] : types_) out.push_back(&type);
  return out;
}

void Registry::AddAnnotator(AnnotatorFactory factory) {
  CheckDescription(factory.description);
  const auto& name = factory.description.name;
  if (auto it = annotators_.find(name); it != annotators_.end()) {
    throw PluginError("annotator '" + name + "' is registered by both " +
                      it->second.description.origin + " and " + factory.description.origin);
  }
  std::string key = name;
  annotators_.emplace(std::move(key), std::move(factory));
}

const AnnotatorFactory* Registry::FindAnnotator(std::string_view name) const noexcept {
  auto it = annotators_.find(name);
  return it == annotators_.end() ? nullptr : &it->second;
}

const AnnotatorFactory& Registry::GetAnnotator(std::string_view name) const {
  if (const auto* factory = FindAnnotator(name)) return *factory;
  std::string message = "unknown annotator '" + std::string(name) + "'";
  const auto similar = SimilarAnnotatorNames(name);
  if (!similar.empty()) {
    message += "; did you mean ";
    for (std::size_t i = 0; i < similar.size(); ++i) {
      message += (i ? ", " : "") + similar[i];
    }
    message += "?";
  } else if (annotators_.empty()) {
    message += "; no annotators are registered (are plugins on PERCAS_PLUGIN_PATH?)";
  } else {
    message += "; known annotators:";
    for (const auto& [known, factory] : annotators_) message += " " + known;
  }
  if (similar.empty() && !searched_dirs_.empty()) {
    message += "; plugins were searched in:";
    for (const auto& dir : searched_dirs_) message += " " + dir;
    message += " (add a directory with PERCAS_PLUGIN_PATH or --plugin-path)";
  }
  for (const auto& failure : plugin_failures_) message += "; not loaded: " + failure;
  throw Error(message);
}

std::vector<const AnnotatorDescription*> Registry::annotators() const {
  std::vector<const AnnotatorDescription*> out;
  for (const auto& [name, factory] : annotators_) out.push_back(&factory.description);
  return out;
}

std::vector<std::string> Registry::SimilarAnnotatorNames(std::string_view name) const {
  std::vector<std::pair<std::size_t, std::string>> scored;
  for (const auto& [known, factory] : annotators_) {
    const auto distance = EditDistance(name, known);
    const bool prefix = known.size() >= name.size() && !name.empty() &&
                        EditDistance(name, std::string_view(known).substr(0, name.size())) <= 1;
    if (distance <= std::max<std::size_t>(2, known.size() / 3) || prefix) {
      scored.emplace_back(distance, known);
    }
  }
  std::sort(scored.begin(), scored.end());
  std::vector<std::string> out;
  for (std::size_t i = 0; i < scored.size() && i < 3; ++i) out.push_back(scored[i].second);
  return out;
}

}  // namespace percas
