#include <algorithm>
#include <chrono>

#include "percas/annotator/annotator.h"
#include "percas/annotator/contract.h"
#include "percas/error.h"
#include "percas/memory/perceptual_memory.h"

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
  if (uses(Service::kMemory)) {
    granted.memory = offered.memory;
    granted.put_object = offered.put_object;
    granted.attributes = offered.attributes;
  }
  if (uses(Service::kClock)) granted.clock_ns = offered.clock_ns;
  return granted;
}

void Annotator::PutObject(const StoredObject& object) const {
  if (services_.put_object) {
    services_.put_object(object);
    return;
  }
  if (!services_.memory) throw Error("object " + object.id + ": the run has no perceptual memory to store it in");
  services_.memory->PutObject(object);
}

}  // namespace percas
