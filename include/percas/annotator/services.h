#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "percas/memory/object_attribute.h"

#include "percas/types/enum_names.h"

namespace percas {

class PerceptualMemory;
struct StoredObject;

// What the engine lends a step that declares it in its contract
// (spec.Uses(Service::kMemory)), in the spirit of MediaPipe's services: the
// run's resources reach an annotator without a parameter injected by name
// and without the annotator opening them a second time.
enum class Service {
  kMemory,  // the run's perceptual memory (percas run --memory), when it has one
  kClock,   // wall-clock time, replaceable in tests and replays
};
PERCAS_ENUM_NAMES(Service, "memory", "clock")

// The services of one run. Owned by the caller; valid from Open to Close.
struct Services {
  PerceptualMemory* memory = nullptr;
  // Where object beliefs written through the memory service go: the run's
  // background writer (percas run --memory), queued behind the scenes, so
  // that a stalling database does not stall the frame. Empty: memory's
  // PutObject, in the calling thread.
  std::function<void(const StoredObject&)> put_object;
  std::function<std::int64_t()> clock_ns;  // ns since the epoch; empty: the system clock
  // With the memory: the queryable attributes the run's steps declare
  // (Contract::attributes), so that what a step remembers of an object is
  // what queries can ask, whichever plugins the pipeline holds. The engine
  // fills it.
  std::vector<AttributeSource> attributes;
};

// The system clock in ns since the epoch (the one default clock).
std::int64_t SystemClockNs() noexcept;

}  // namespace percas
