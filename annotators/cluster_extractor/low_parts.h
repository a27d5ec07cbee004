#pragma once

#include <vector>

#include "common/plane_geometry.h"
#include "percas/cas/point_cloud.h"

namespace percas::annotators {

struct LowPartOptions {
  float below = 0.012f;      // the clusters' min_height: lower points are candidates
  float tolerance = 0.015f;  // neighbours closer than tolerance · max(1, depth) connect
  int min_points = 100;      // smaller low regions stay with the plane
  // The least rise above the plane, metres, whatever the measured noise:
  // below it a surface cannot be told from the plane by height.
  float min_rise = 0.004f;
  // Candidates face up within this angle; an object's wall below the band
  // does not (it would join its neighbours' parts).
  float max_tilt_deg = 35.f;
};

// The surfaces that stand on the plane lower than the clusters' band: the
// handles of a pot standing upside down, the rim of a plate, the edge of a
// book. The band's lower limit has to clear the plane's noise point by
// point; averaged over a few pixels, and over the plane's own level nearby
// (neither a real table nor a sensor's depth is flat), the noise is several
// times smaller, so a surface a few millimetres up stands out. Candidates
// are the points near `clusters` in the image that none of them holds,
// facing up, whose height over the local level averaged over a 5×5 window
// is above both min_rise and four times that average's spread over the
// plane near the clusters (measured per frame in units of depth², since a
// depth sensor's noise grows with the square of the range; a noisier
// sensor raises it). Each connected, compact region of them (not a ring of
// blurred depth round an object's base) of at least min_points whose
// median height clears the same threshold is returned, standing alone or
// touching a cluster: the caller clusters it with the band, where concave
// creases split it off as a part of its own or smooth junctions keep it
// with its object.
// An unorganized cloud is looked at through its SensorView.
std::vector<int> LowSurfaces(const PointCloud& cloud, const PlaneFrame& frame,
                             const std::vector<std::vector<int>>& clusters, const LowPartOptions& options);

}  // namespace percas::annotators
