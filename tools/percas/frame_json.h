#pragma once

#include <string>

#include "percas/cas/cas.h"
#include "percas/engine.h"
#include "percas/registry.h"

// The CLI's output (docs/output.md): what `percas run` prints and writes;
// the library itself hands results over as a Cas and a FrameResult.
namespace percas {

// One line of the documented output contract (docs/output.md).
std::string FrameToJsonLine(const Cas& cas, const FrameResult& result);

// The inverse, for drawing a finished run (percas render): adds to `cas`
// (the frame read again from its source) the planes, hypotheses and
// annotations of one JSON line. Object k's points are the pixels of value k
// in `mask` (the run's --masks; without one, none: only its ROI is known).
// Annotations of types no loaded plugin registers are skipped; returns how
// many. Throws Error naming the field when the line is not such output.
std::size_t RestoreFrameJson(const std::string& line, const Registry& registry, const Image* mask, Cas& cas);

// The object mask (--masks, written as a 16-bit PNG): Mono16 of the
// cloud's grid (N×1 when unorganized), 0 = no object, k = the k-th
// hypothesis (1-based, as in the output's "objects"); pixel index = cloud
// index. Throws Error naming the frame when it has no cloud.
Image ObjectMask(const Cas& cas);

}  // namespace percas
