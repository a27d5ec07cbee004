#pragma once

#include <string>

namespace percas {

// How long one pipeline step took on one frame. Apart from the engine so
// that what stores timings (the scene codec, the memory) need not see it.
struct StepTiming {
  std::string step;
  double ms = 0;
};

}  // namespace percas
