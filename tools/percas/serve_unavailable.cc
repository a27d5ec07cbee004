// percas serve in a build without cpp-httplib (PERCAS_WITH_SERVE=OFF).
#include "commands.h"
#include "percas/error.h"

namespace percas::cli {

int Serve(const Registry&, const ServeArguments&) {
  throw ConfigError("serve: this percas was built without the web browser (PERCAS_WITH_SERVE=OFF; install libcpp-httplib-dev and rebuild)");
}

}  // namespace percas::cli
