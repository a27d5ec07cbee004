#pragma once

#define PERCAS_VERSION_STRING "0.1.0"

// Bumped whenever a public header changes a class layout, a virtual table or
// an inline function that plugins compile in. The loader refuses plugins built
// against another value, because such a plugin would crash rather than fail.
// A plugin reports the value its own sources saw (plugin.h), not the one the
// prebuilt entry library was compiled with. 2: contracts gained optional
// reads, parameters are assigned through Options visitors. 3: Services
// gained put_object (asynchronous belief writes).
#ifndef PERCAS_ABI_VERSION
#define PERCAS_ABI_VERSION 3
#endif

namespace percas {

// The version and ABI of the libpercas actually loaded (may differ from the
// macros above when an application was built against other headers).
const char* LibraryVersion() noexcept;
int LibraryAbiVersion() noexcept;

}  // namespace percas
