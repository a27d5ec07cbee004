#include <algorithm>
#include <chrono>

#include "percas/annotator/contract.h"

namespace percas {

std::int64_t SystemClockNs() noexcept {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

Services GrantedServices(const Contract& contract, const Services& offered) {
  const auto uses = [&](Service s) {
    return std::find(contract.services.begin(), contract.services.end(), s) != contract.services.end();
  };
  Services granted;
  if (uses(Service::kMemory)) granted.memory = offered.memory;
  if (uses(Service::kClock)) granted.clock_ns = offered.clock_ns;
  return granted;
}

}  // namespace percas
