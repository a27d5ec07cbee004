#pragma once

#include <functional>
#include <memory>
#include <string>

#include "percas/annotator/annotator_description.h"
#include "percas/annotator/status.h"
#include "percas/cas/cas.h"

namespace percas {

// The framework's handle on one configured annotator. Implemented inside
// the plugin (GuardedAnnotator), so no exception ever crosses the plugin
// boundary: every call returns a Status instead.
class AnnotatorInstance {
 public:
  virtual ~AnnotatorInstance() = default;
  // `services` holds only what the annotator's contract declares.
  virtual Status Open(const Services& services) noexcept = 0;
  virtual Status Process(Cas& cas) noexcept = 0;
  virtual Status Close() noexcept = 0;
};

struct AnnotatorFactory {
  AnnotatorDescription description;
  // Creates an instance with the given (validated) parameters; parameters
  // not given keep their defaults. Never throws: on failure returns nullptr
  // and writes the reason to *error.
  std::function<std::unique_ptr<AnnotatorInstance>(const ParamValues& params, std::string* error)>
      create;
};

}  // namespace percas
