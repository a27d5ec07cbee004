#pragma once

// Include this in the one source file of a plugin that registers its
// annotators and types:
//
//   PERCAS_REGISTER_ANNOTATOR(PointCounter, "PointCounter");
//   PERCAS_REGISTER_TYPE(PointCount);
//
// and build the plugin with percas_add_plugin() from the CMake package, which
// links the entry points the loader looks for (percas_plugin_abi_version,
// percas_plugin_register).

#include <functional>

#include "percas/plugin_registrar.h"
#include "percas/version.h"

namespace percas::plugin_detail {

using RegistrationFn = void (*)(PluginRegistrar&);

// Hidden: every plugin has its own list, even when several are loaded.
// `abi_version` is PERCAS_ABI_VERSION as the plugin's own sources saw it.
__attribute__((visibility("hidden"))) void AddLocalRegistration(RegistrationFn fn, int abi_version);

struct AutoRegistration {
  // Inline, so compiled into the plugin with the plugin's headers.
  explicit AutoRegistration(RegistrationFn fn) { AddLocalRegistration(fn, PERCAS_ABI_VERSION); }
};

}  // namespace percas::plugin_detail

#define PERCAS_PLUGIN_CONCAT_INNER(a, b) a##b
#define PERCAS_PLUGIN_CONCAT(a, b) PERCAS_PLUGIN_CONCAT_INNER(a, b)

#define PERCAS_REGISTER_ANNOTATOR(AnnotatorClass, Name)                                    \
  static const ::percas::plugin_detail::AutoRegistration PERCAS_PLUGIN_CONCAT(      \
      percas_annotator_registration_, __LINE__)(                                   \
      [](::percas::PluginRegistrar& registrar) { registrar.Annotator<AnnotatorClass>(Name); })

#define PERCAS_REGISTER_TYPE(FsType)                                                \
  static const ::percas::plugin_detail::AutoRegistration PERCAS_PLUGIN_CONCAT(      \
      percas_type_registration_, __LINE__)(                                        \
      [](::percas::PluginRegistrar& registrar) { registrar.Type<FsType>(); })
