#pragma once

#include <cstdint>

#include "percas/annotator/services.h"
#include "percas/annotator/status.h"
#include "percas/cas/cas.h"

namespace percas {

namespace detail {
template <class A>
class GuardedAnnotator;
}  // namespace detail

// Base class of every annotator. A subclass also provides
//
//   static void Declare(AnnotatorSpec<Self>& spec);
//
// which documents it, states its contract and binds its parameters to
// members (see annotator_spec.h). The framework then
//   1. default-constructs it and assigns the validated parameters,
//   2. lends it the services it declared and calls Open() once before the
//      first frame,
//   3. calls Process() once per frame,
//   4. calls Close() once after the last frame.
// Exceptions thrown from any of these are caught inside the plugin and
// reported as errors naming the annotator and the frame.
class Annotator {
 public:
  virtual ~Annotator() = default;

  virtual Status Open() { return Status::Ok(); }
  virtual Status Process(Cas& cas) = 0;
  virtual void Close() {}

 protected:
  // The services the annotator declared (spec.Uses), from Open on. The run's
  // memory is null when the run has none or the service was not declared.
  PerceptualMemory* memory() const noexcept { return services_.memory; }
  // Stores an object belief in the run's memory the way the run stores
  // (asynchronously when it has a writer). Needs Service::kMemory; throws
  // Error when the run has no memory, or what a synchronous store throws.
  void PutObject(const StoredObject& object) const;
  // Wall-clock ns since the epoch from the run's clock; the system clock
  // unless the run gives another (a test, a replay at recorded times).
  std::int64_t Now() const { return services_.clock_ns ? services_.clock_ns() : SystemClockNs(); }
  // With Service::kMemory: the queryable attributes the run's steps declare.
  const std::vector<AttributeSource>& attribute_sources() const noexcept { return services_.attributes; }

 private:
  template <class A>
  friend class detail::GuardedAnnotator;
  Services services_;
};

}  // namespace percas
