#include "percas/version.h"

namespace percas {

const char* LibraryVersion() noexcept { return PERCAS_VERSION_STRING; }
int LibraryAbiVersion() noexcept { return PERCAS_ABI_VERSION; }

}  // namespace percas
