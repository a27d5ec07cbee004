#pragma once

#include <optional>

#include "model_io.h"
#include "recognition.h"

namespace percas::annotators::psorr {

struct SegmentRecognition {
  std::optional<Recognition> best;  // the highest-scoring verified model, if any
  RecognitionStats stats;
  double decompose_seconds = 0;
};

// What PSORR does with one object segment (a hypothesis' thinned oriented
// points): decomposition with the library's options, recognition verified
// against the segment's points and, with `view`, the sensor's free space,
// and the best result. The annotator and percas_bench_psorr both call it, so
// the benchmark measures what the pipeline runs.
SegmentRecognition RecognizeSegment(const OrientedPointSet& segment, const ModelLibrary& library,
                                    const SensorView* view);

}  // namespace percas::annotators::psorr
