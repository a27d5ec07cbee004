#pragma once

#include "percas/annotator/status.h"
#include "percas/cas/cas.h"

namespace percas {

// Base class of every annotator. A subclass also provides
//
//   static void Declare(AnnotatorSpec<Self>& spec);
//
// which documents it, states its contract and binds its parameters to
// members (see annotator_spec.h). The framework then
//   1. default-constructs it and assigns the validated parameters,
//   2. calls Open() once before the first frame,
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
};

}  // namespace percas
