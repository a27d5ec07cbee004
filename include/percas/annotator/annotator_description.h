#pragma once

#include <string>
#include <vector>

#include "percas/annotator/contract.h"
#include "percas/annotator/parameter.h"

namespace percas {

// Everything known about a registered annotator without instantiating it:
// what `percas describe ANNOTATOR` prints and what pipelines are checked by.
struct AnnotatorDescription {
  std::string name;
  std::string doc;
  Contract contract;
  std::vector<ParamDecl> params;
  std::string origin;  // plugin file that registered it

  const ParamDecl* FindParam(std::string_view param) const noexcept {
    for (const auto& p : params) {
      if (p.name == param) return &p;
    }
    return nullptr;
  }
};

}  // namespace percas
