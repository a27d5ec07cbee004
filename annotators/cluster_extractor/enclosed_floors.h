#pragma once

#include <vector>

#include "common/plane_geometry.h"
#include "percas/cas/point_cloud.h"

namespace percas::annotators {

struct EnclosedFloorOptions {
  float below = 0.012f;     // the clusters' min_height: lower points are candidates
  float tolerance = 0.015f; // neighbours closer than tolerance · max(1, depth) connect
  int min_points = 300;     // smaller floors stay with the plane (a handle's hole shows the table)
  float min_enclosure = 0.8f;  // share of the floor's valid border pixels that clusters hold
  float min_rise = 0.002f;  // median height above the plane, metres: the plane seen through a gap is at 0
  // A floor meeting a cluster where that cluster's normals lie within this
  // of the floor's (a bowl's curved inside) is part of it; at a crease
  // (a pot's wall standing on its floor) it is a part of its own.
  float concavity_tolerance_deg = 35.f;
};

// The floors of open containers (the inside of a bowl, a pot, a box): a
// surface lower than the clusters' band, so taken for the plane, that the
// image shows enclosed by clusters rather than continuing into the plane,
// inside their footprint on the plane, facing up, and raised above the
// plane by the container's bottom. Where the floor meets the container's
// inside smoothly it joins that cluster; where it meets it at a concave
// crease it is a part of its own, as ClusterExtractor splits at concave
// boundaries elsewhere. The enclosure is an image property: an
// unorganized cloud is looked at through a virtual pinhole image from its
// sensor (its points are in the sensor's frame). Adds to `clusters`, whose
// order it keeps.
void AddEnclosedFloors(const PointCloud& cloud, const PlaneFrame& frame, std::vector<std::vector<int>>& clusters,
                       const EnclosedFloorOptions& options);

}  // namespace percas::annotators
