#pragma once

#include <string>

#include "percas/cas/cas.h"
#include "percas/typesystem/plane.h"
#include "support/test_support.h"

namespace percas::test {

// A small frame for the memory tests: a 32×24 plane at 1 + 0.1·index m, a
// support plane annotation (inlier count 700 + index) and one hypothesis
// carrying a plane annotation of its own.
inline Cas StoredFrame(std::uint64_t index, std::int64_t stamp_ns) {
  Cas cas = MakeCas(MakePlaneCloud(32, 24, 1.0f + 0.1f * static_cast<float>(index)), index,
                    "frame_" + std::to_string(index) + ".pcd");
  cas.set_stamp_ns(stamp_ns);
  cas.set_frame_id("frame_" + std::to_string(index));
  Plane plane;
  plane.coefficients = Eigen::Vector4f(0, 0, -1, 1.0f + 0.1f * static_cast<float>(index));
  plane.inlier_count = 700 + static_cast<std::int64_t>(index);
  plane.hull = {{0, 0, 1}, {1, 0, 1}, {0, 1, 1}};
  cas.set_producer("planes");
  cas.Annotate(plane, 0.9f);
  Hypothesis& h = cas.AddHypothesis({1, 2, 3}, Roi{1, 0, 3, 1});
  cas.Annotate(h, plane, 0.5f);
  return cas;
}

}  // namespace percas::test
