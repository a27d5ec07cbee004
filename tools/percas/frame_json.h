#pragma once

#include <string>

#include "percas/cas/cas.h"
#include "percas/engine.h"

// The CLI's output (docs/output.md): what `percas run` prints and writes;
// the library itself hands results over as a Cas and a FrameResult.
namespace percas {

// One line of the documented output contract (docs/output.md).
std::string FrameToJsonLine(const Cas& cas, const FrameResult& result);

// 16-bit PNG: 0 = no object, k = the k-th hypothesis (1-based, as in the
// output's "objects"); pixel index = cloud index. Throws IoError.
void WriteObjectMask(const std::string& path, const Cas& cas);

}  // namespace percas
