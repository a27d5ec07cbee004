// The entry points of a percas plugin, linked into every plugin by
// percas_add_plugin() (library percas::plugin_entry). This file is compiled
// once, with libpercas; the ABI a plugin reports is the one its own
// registrations were compiled with (plugin.h), so a plugin built from older
// headers against a newer entry library is still refused.
#include <cstdio>
#include <cstring>
#include <vector>

#include "percas/plugin.h"

#ifndef PERCAS_PLUGIN_ABI_VERSION
#define PERCAS_PLUGIN_ABI_VERSION PERCAS_ABI_VERSION
#endif

namespace percas::plugin_detail {
namespace {

std::vector<RegistrationFn>& LocalRegistrations() {
  static std::vector<RegistrationFn> registrations;
  return registrations;
}

// 0 until the first registration; -1 when sources disagree.
int& HeaderAbiVersion() {
  static int version = 0;
  return version;
}

}  // namespace

void AddLocalRegistration(RegistrationFn fn, int abi_version) {
  LocalRegistrations().push_back(fn);
  int& seen = HeaderAbiVersion();
  if (seen == 0) {
    seen = abi_version;
  } else if (seen != abi_version) {
    seen = -1;  // sources compiled against different percas headers
  }
}

}  // namespace percas::plugin_detail

extern "C" {

__attribute__((visibility("default"))) int percas_plugin_abi_version() noexcept {
  const int from_headers = percas::plugin_detail::HeaderAbiVersion();
  return from_headers != 0 ? from_headers : PERCAS_PLUGIN_ABI_VERSION;
}

__attribute__((visibility("default"))) const char* percas_plugin_percas_version() noexcept {
  return PERCAS_VERSION_STRING;
}

// Returns 0 on success; otherwise writes the reason to `error` and returns 1.
__attribute__((visibility("default"))) int percas_plugin_register(
    percas::PluginRegistrar* registrar, char* error, std::size_t error_size) noexcept {
  try {
    for (auto fn : percas::plugin_detail::LocalRegistrations()) fn(*registrar);
    return 0;
  } catch (...) {
    const std::string message = percas::detail::CurrentExceptionMessage();
    std::snprintf(error, error_size, "%s", message.c_str());
    return 1;
  }
}

}  // extern "C"
