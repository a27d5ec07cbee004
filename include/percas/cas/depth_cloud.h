#pragma once

#include <optional>
#include <vector>

#include "percas/cas/camera_intrinsics.h"
#include "percas/cas/image.h"
#include "percas/cas/point_cloud.h"

namespace percas {

// The organized cloud of a registered depth image: point (u, v) is the
// depth pixel back-projected through the pinhole `k`; pixels without a
// measurement (0) are NaN. The RGB-D source builds its clouds with it, and
// the scene codec rebuilds stored clouds with it, so both agree to the bit.
// Throws Error when the depth image is not Mono16 of k's size.
PointCloud CloudFromDepth(const Image& depth, const CameraIntrinsics& k);

// Whether `positions` are exactly CloudFromDepth(depth, k)'s (bit for bit
// where there is depth, NaN where there is none).
bool PositionsMatchDepth(const std::vector<Eigen::Vector3f>& positions, const Image& depth,
                         const CameraIntrinsics& k);

// Per-point colours of an organized cloud from a registered RGB8 image of
// its size, and the test whether they are exactly that image's pixels.
void ColorsFromImage(const Image& color, std::vector<Rgb>& colors);
bool ColorsMatchImage(const std::vector<Rgb>& colors, const Image& color);

// The pinhole an organized cloud was taken through, from its own points
// (least squares of pixel coordinates on x/z and y/z), for sources without
// intrinsics; nullopt for an unorganized cloud or too few points.
std::optional<CameraIntrinsics> EstimateIntrinsics(const PointCloud& cloud);

}  // namespace percas
