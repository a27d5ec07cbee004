#pragma once

#include <string>
#include <vector>

#include "percas/cas/view.h"

namespace percas {

// What an annotator reads and writes: artifact views and annotation types
// (by registered type name), plus the value domain of its symbolic outputs.
// The pipeline validator checks every read against the source and the
// earlier steps before the first frame is read.
struct Contract {
  struct Domain {
    std::string feature;  // "<TypeName>.<feature>", e.g. "percas.Shape.shape"
    std::vector<std::string> values;
  };

  std::vector<View> reads_views;
  std::vector<View> writes_views;
  std::vector<std::string> reads_types;
  std::vector<std::string> writes_types;
  std::vector<Domain> domains;
};

}  // namespace percas
