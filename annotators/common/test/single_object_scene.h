#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>

#include "percas/cas/cas.h"
#include "percas/typesystem/shape_label.h"

namespace percas::annotators::test {

// One object of the given shape and size in the middle of a generated
// 320×240 table scene, run through NormalEstimator, PlaneAnnotator and
// ClusterExtractor (with `cluster_params`), ready for the step under test.
Cas SegmentedSingleObject(ShapeName shape, const Eigen::Vector3d& dimensions, std::uint64_t seed,
                          const std::string& cluster_params = "{}");

}  // namespace percas::annotators::test
