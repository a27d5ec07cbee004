#pragma once

#include <Eigen/Core>
#include <vector>

#include "percas/cas/point_cloud.h"

namespace percas::annotators {

struct FlatObjectOptions {
  float max_height = 0.02f;       // flat objects lie within this of the plane, metres
  float min_distance = 4.0f;      // colour distance from the plane's colour, in standard deviations
  float tolerance = 0.015f;       // neighbours closer than tolerance · max(1, depth) connect
  int min_points = 100;
  // Points whose colour (8 × 8 × 8 RGB bins) covers more than this share of
  // the plane's near points are the plane's own texture (a patterned
  // table), not an object; so is a component whose main colour covers more
  // than a third of this share of the rest of the plane. A flat object
  // covering more of the visible plane than that is missed, and several
  // large flat objects of one colour can hide each other.
  float max_plane_share = 0.15f;
  // Points whose colour is the plane's colour dimmed to between this share
  // of its brightness and all of it are shadow on the plane. Darker than
  // this, chromaticity is too noisy to tell a shadow from a dark object.
  float min_shadow_brightness = 0.3f;

  template <class V>
  void Serialize(V& v) {
    v.Param("max_height", max_height, "points within this of the plane, metres")
        .Range(0.001, 0.1);
    v.Param("min_distance", min_distance,
            "colour distance from the plane's colour model, standard deviations")
        .Range(0.5, 50);
    v.Param("tolerance", tolerance, "neighbour distance · max(1, depth), metres")
        .Range(0.001, 0.5);
    v.Param("min_points", min_points, "smallest flat object, points").Range(1, 1e7);
    v.Param("max_plane_share", max_plane_share,
            "colours covering more than this share of the plane's near points are its texture, "
            "not objects")
        .Range(0.0, 1.0);
    v.Param("min_shadow_brightness", min_shadow_brightness,
            "the plane's colour dimmed to between this share of its brightness and all of it is shadow, "
            "not an object (1 disables)")
        .Range(0.0, 1.0);
  }
};

// Flat objects on a plane (cutlery, paper): points near the plane, facing
// up like it, inside its hull, not already in a hypothesis, whose colour lies
// more than min_distance standard deviations (Mahalanobis, RGB) from the
// colour of the plane's own near points and is not that colour in shadow,
// split into connected components.
// Components within 2 pixels of an existing hypothesis are its base and are
// dropped. Points of colours common on the plane (texture, see
// max_plane_share) belong to no object. Largest first.
std::vector<std::vector<int>> DetectFlatObjects(const PointCloud& cloud, const Eigen::Vector4f& plane,
                                                const std::vector<Eigen::Vector3f>& hull,
                                                const std::vector<char>& taken, const FlatObjectOptions& options);

}  // namespace percas::annotators
