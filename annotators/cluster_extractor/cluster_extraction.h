#pragma once

#include <Eigen/Core>
#include <vector>

#include "percas/cas/point_cloud.h"
#include "common/cluster_roi.h"
#include "convex_segmentation.h"

namespace percas::annotators {

struct ClusterOptions {
  float min_height = 0.012f;  // above the plane, metres: lower points are the plane itself
  float max_height = 0.6f;
  // Neighbouring points closer than tolerance · max(1, depth) are connected.
  float tolerance = 0.015f;
  int min_points = 100;
  int max_points = 500000;
  // Objects near the edge of the view stand where the visible table is not:
  // a cluster is also kept when its base touches the plane (lowest point
  // within base_height) and its centroid is within hull_margin of the hull.
  float hull_margin = 0.1f;
  float base_height = 0.03f;
  // Connected components are split at concave boundaries (touching and
  // stacked objects) when the cloud has normals.
  bool split_concave = true;
  ConvexSegmentationOptions convexity;
  // Clusters that are walls, backsplashes or cupboard sides are dropped
  // (IsBoundingWall).
  bool drop_walls = true;
  // The floors inside open containers (a bowl, a pot) lie below
  // min_height; they are parts of their own (AddEnclosedFloors).
  bool enclosed_floors = true;
  // Surfaces lower than min_height but clearly above the plane's noise
  // (the handles of a pot upside down, a plate's rim) join the band
  // (LowSurfaces).
  bool low_parts = true;

  template <class V>
  void Serialize(V& v) {
    v.Param("min_height", min_height, "lowest point height above the plane, metres").Range(0.0, 1.0);
    v.Param("max_height", max_height, "highest point height above the plane, metres").Range(0.0, 5.0);
    v.Param("tolerance", tolerance, "neighbours closer than tolerance · max(1, depth) metres join one cluster")
        .Range(0.001, 0.5);
    v.Param("min_points", min_points, "smallest hypothesis, points").Range(1, 1e7);
    v.Param("max_points", max_points, "largest hypothesis, points").Range(1, 1e8);
    v.Param("hull_margin", hull_margin,
            "a cluster mostly outside the plane's hull is kept when its base touches the plane and its "
            "centroid is this close to the hull, metres (objects at the edge of the view)")
        .Range(0.0, 2.0);
    v.Param("split_concave", split_concave,
            "split clusters at concave boundaries between surface patches (touching and stacked objects); "
            "needs normals");
    v.Param("drop_walls", drop_walls,
            "drop clusters that are one vertical plane bounding the support (walls, backsplashes, cupboard "
            "sides: no support points beyond them)");
    v.Param("enclosed_floors", enclosed_floors,
            "find the floor inside open containers (a pot, a bowl): lower than min_height, but enclosed by the "
            "container in the image and raised above the plane; a part of its own where it meets the walls at a "
            "crease, else the container's");
    v.Param("low_parts", low_parts,
            "also cluster surfaces near the objects lower than min_height but clearly above the plane's "
            "measured noise (the handles of a pot upside down, a plate's rim): compact, facing up, at least "
            "min_points; the concave split makes them parts of their own at a crease");
    convexity.Serialize(v);
  }
  // Throws std::invalid_argument when the heights or sizes contradict.
  void Validate() const;
};

// True for a cluster that is one vertical plane bounding the support: at
// least 85 % of its points within 2 cm of their least-squares plane, that
// plane within 15° of perpendicular to the support, at least 30 cm across,
// and (almost) none of the support's own points beyond it, as with a wall
// behind a counter. A box's face is vertical and planar too, but the table
// continues beyond its plane beside the box.
bool IsBoundingWall(const PointCloud& cloud, const std::vector<int>& cluster, const Eigen::Vector4f& support);

// Object hypotheses on a supporting plane: the points between min_height and
// max_height above it, split into connected components (8-neighbour pixels
// on organized clouds, PCL's Euclidean clustering otherwise), each split at
// its concave boundaries (SplitAtConcaveBoundaries), keeping the
// components that stand on the plane: at least half of their points project
// inside its hull, or their base touches it near the hull (see hull_margin),
// and that are not walls bounding it (IsBoundingWall), and the floors
// inside open containers among them (AddEnclosedFloors). With low_parts
// the band also holds the surfaces under it that LowSurfaces finds near the
// components. Largest first.
std::vector<std::vector<int>> ExtractClusters(const PointCloud& cloud, const Eigen::Vector4f& plane,
                                              const std::vector<Eigen::Vector3f>& hull,
                                              const ClusterOptions& options);


}  // namespace percas::annotators
