#pragma once

#include <string>

#include "percas/annotator/contract.h"
#include "percas/cas/cas.h"

namespace percas::detail {

// What a step could change that its contract must declare.
struct StepOutputs {
  std::size_t hypotheses = 0;
  bool normals = false;
  bool color_labels = false;
};

StepOutputs OutputsOf(const Cas& cas);

// The first thing the step named `step` wrote (annotations it produced,
// hypotheses, the normals or colour-label views) that `contract` does not
// declare; empty when it kept to it. Reads are not checked.
std::string UndeclaredWrite(const Cas& cas, const std::string& step, const Contract& contract,
                            const StepOutputs& before);

}  // namespace percas::detail
