#pragma once

#include <vector>

#include "percas/cas/point_cloud.h"

namespace percas::annotators {

struct ConvexSegmentationOptions {
  // Side of the surface patches the adjacency graph is built on, metres.
  // Larger patches average more sensor noise into their normals; smaller
  // ones resolve thinner parts.
  float patch_size = 0.015f;
  // A concave connection whose normals differ by less than this still joins
  // (noise and gently curved surfaces); degrees.
  float concavity_tolerance_deg = 35.f;
  // LCCP's sanity criterion: a convex-looking connection across a step (the
  // patches' offset is nearly along their normals' cross product) is cut.
  bool sanity_check = true;
  // Segments smaller than this join the neighbour they share most boundary
  // with: printed labels, handles' stubs and noisy rims are not objects.
  int min_segment_points = 300;
  // Neighbouring points closer than tolerance · max(1, depth) touch.
  // ExtractClusters sets it to its own tolerance.
  float tolerance = 0.015f;

  template <class V>
  void Serialize(V& v) {
    v.Param("patch_size", patch_size, "side of the surface patches whose normals decide convexity, metres")
        .Range(0.005, 0.2);
    v.Param("concavity_tolerance", concavity_tolerance_deg,
            "concave connections whose normals differ by less than this still join, degrees")
        .Range(0.0, 90.0);
    v.Param("min_segment_points", min_segment_points,
            "parts smaller than this join the neighbouring part they touch most, points")
        .Range(1, 1e7);
  }
};

// Splits a connected set of points at concave boundaries, after the local
// convexity idea of Stein et al. (LCCP, CVPR 2014): small surface patches
// with mean normals form an adjacency graph; an edge is convex when the
// patches' normals open away from each other ((n1 − n2)·(x1 − x2) > 0) or
// differ by less than the concavity tolerance; the segments are the
// components joined by convex edges. Two boxes stacked or touching meet at
// a concave edge and come apart; the faces of one box meet at convex edges
// and stay together.
//
// Organized clouds build patches from a pixel grid, others from a voxel
// grid. Needs normals (NaN-normal points are attached to the segment they
// touch). Every input index lands in exactly one output segment; largest
// first.
std::vector<std::vector<int>> SplitAtConcaveBoundaries(const PointCloud& cloud, const std::vector<int>& component,
                                                       const ConvexSegmentationOptions& options);

class SensorView;

// The same for an unorganized cloud, split in its SensorView's image, where
// patches follow the pixel grid as on an organized cloud (voxel patches
// straddle creases: stacked boxes came apart half as often). A point takes
// the part of its pixel, or of the nearest pixel round it (up to 2 away)
// that has one; points the image does not show near the component join the
// largest part. Every input index lands in exactly one output segment;
// largest first.
std::vector<std::vector<int>> SplitAtConcaveBoundaries(const SensorView& view, const PointCloud& cloud,
                                                       const std::vector<int>& component,
                                                       const ConvexSegmentationOptions& options);

// The convexity test on two patches (centroids x, unit normals n towards the
// sensor): true when they may join.
bool ConvexlyConnected(const Eigen::Vector3f& x1, const Eigen::Vector3f& n1, const Eigen::Vector3f& x2,
                       const Eigen::Vector3f& n2, const ConvexSegmentationOptions& options);

}  // namespace percas::annotators
