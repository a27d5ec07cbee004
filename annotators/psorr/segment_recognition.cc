#include "segment_recognition.h"

#include <chrono>

namespace percas::annotators::psorr {

SegmentRecognition RecognizeSegment(const OrientedPointSet& segment, const ModelLibrary& library,
                                    const SensorView* view) {
  SegmentRecognition out;
  const auto start = std::chrono::steady_clock::now();
  const PrimitiveGraph graph = Decompose(segment.points, segment.normals, library.options().decompose);
  out.decompose_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  auto found = Recognize(graph, library, &out.stats, &segment.points, view);
  if (!found.empty()) out.best = std::move(found.front());
  return out;
}

}  // namespace percas::annotators::psorr
