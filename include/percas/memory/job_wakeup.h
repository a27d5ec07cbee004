#pragma once

#include <chrono>
#include <string>

namespace percas {

// How an idle worker waits for work (docs/workers.md, "Wake-up"). Wait
// returns once the store reports a change to its jobs or `timeout` has
// passed, whichever is first; a worker then tries to claim again either
// way, so a missed or spurious wake-up costs at most one poll. The
// default polls: it sleeps for the timeout. A MongoDB store on a replica
// set wakes on a change stream of its jobs collection. Not thread-safe: one
// per worker thread, used while its memory lives.
class JobWakeup {
 public:
  virtual ~JobWakeup() = default;
  virtual void Wait(std::chrono::milliseconds timeout);
  // "polling", or "change stream"; and why it polls where it cannot do
  // better (a standalone MongoDB server), for the worker's log.
  virtual std::string Mode() const { return "polling"; }
};

}  // namespace percas
