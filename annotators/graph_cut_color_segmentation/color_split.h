#pragma once

#include <vector>

#include "color_graph.h"
#include "percas/cas/point_cloud.h"

namespace percas::annotators {

struct ColorSplitOptions {
  int min_part_points = 300;     // smaller colour regions join the region around them
  float min_part_ratio = 0.1f;   // of the hypothesis' points
  float min_part_width = 0.02f;  // metres: narrower regions are stripes or print, not objects
  // A region enclosed by others is something printed on them, not an object
  // beside them: in organized clouds, one whose border is less than this
  // share hypothesis outline (the rest touching other regions); in
  // unorganized ones, one whose box lies inside its main neighbour's box
  // grown by containment_margin metres.
  float max_print_outline_share = 0.15f;
  float containment_margin = 0.01f;
  // With normals, the geometry of a colour boundary decides too: parts are
  // separate objects only where the surface folds inwards (a concave
  // crease sharper than crease_angle_deg) or steps (neighbours across the
  // boundary at least `step` metres and three times further apart than
  // neighbours beside it); at a convex edge or on one smooth surface they
  // are one object.
  // Each stretch of boundary (cells of seam_cell metres) is judged on its
  // own; the parts are separate objects when at least min_separating_cells
  // stretches show a concave crease or a step (9 cm of boundary: a box on
  // a box whose fronts are nearly flush still folds along its sides), or
  // at least min_separating_share of them do (a short boundary). One or two
  // noisy stretches along a longer printed boundary are neither.
  float crease_angle_deg = 12.f;
  float step = 0.006f;
  float seam_cell = 0.03f;
  int min_separating_cells = 3;
  float min_separating_share = 0.5f;

  template <class V>
  void Serialize(V& v) {
    v.Param("min_part_points", min_part_points, "smallest part a split makes, points")
        .Range(1, 1e7);
    v.Param("min_part_ratio", min_part_ratio,
            "smallest part a split makes, share of the hypothesis' points")
        .Range(0.0, 0.5);
    v.Param("min_part_width", min_part_width,
            "narrower colour regions (stripes, print) never become parts, metres")
        .Range(0.0, 1.0);
    v.Param("containment_margin", containment_margin,
            "a region whose box lies within its main neighbour's box grown by this is print on it, metres")
        .Range(0.0, 0.5);
    v.Param("crease_angle", crease_angle_deg,
            "with normals: a colour boundary separates objects only at a concave crease sharper than this "
            "(degrees) or a depth step")
        .Range(1.0, 90.0);
    v.Param("seam_step", step,
            "with normals: neighbours across a colour boundary this far apart (and 3× further than beside it) "
            "separate objects: a depth step, metres")
        .Range(0.0, 0.2);
  }
};

// Splits one hypothesis into colour-consistent, spatially connected parts
// (conditional Euclidean clustering with "same colour label" as the
// condition, over the graph's neighbour pairs). Regions below the size,
// share or width limits, and regions enclosed by another, join the
// neighbour they share most contacts with; touching regions of one label
// are one part; with normals, parts whose boundary shows no concave crease
// and no depth step are one part (ColorSplitOptions).
// Returns one list of cloud indices per part, largest first;
// a single part means "do not split". Points of `hypothesis` that are not
// graph nodes go with the largest part.
std::vector<std::vector<int>> SplitByColor(const PointCloud& cloud, const std::vector<int>& hypothesis,
                                           const ColorGraph& graph, const std::vector<int>& labels,
                                           const ColorSplitOptions& options);

}  // namespace percas::annotators
