#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <vector>

#include "percas/cas/point_cloud.h"
#include "percas/typesystem/plane.h"

namespace percas::annotators {

struct PlaneDetectionOptions {
  int min_inliers = 2000;               // smallest plane segment kept, points
  double angular_threshold_deg = 3.0;   // normals within this belong to one segment
  double distance_threshold = 0.02;     // metres
  // Points whose surface curvature exceeds this start no plane; PCL's default
  // (0.001) rejects most of a noisy Kinect table beyond a metre.
  double max_curvature = 0.01;
  double merge_angle_deg = 5.0;         // coplanar segments (split by objects) are merged
  double merge_distance = 0.02;         // metres, difference of plane offsets
  double horizontal_tolerance_deg = 15; // how far from level (the pose's up, or the largest plane) a support may tilt
  int hull_samples = 3000;              // inliers used for the hull
  // Coplanar surfaces farther apart than region_gap in the plane (a table
  // and a sideboard at its height) are separate planes; cells of
  // region_cell bin the inliers. Metres.
  double region_cell = 0.05;
  double region_gap = 0.25;
  // Segmentation runs on every decimation-th pixel of every decimation-th
  // row (min_inliers counts full-resolution points); completion then takes
  // every full-resolution point, so planes lose nothing but small segments.
  int decimation = 2;

  template <class V>
  void Serialize(V& v) {
    v.Param("min_inliers", min_inliers, "smallest plane segment, points").Range(50, 1e7);
    v.Param("angular_threshold_deg", angular_threshold_deg,
            "normals within this angle grow one segment").Range(0.5, 30);
    v.Param("distance_threshold", distance_threshold, "metres").Range(0.001, 0.2);
    v.Param("max_curvature", max_curvature,
            "points more curved than this start no plane (noisy far points need more than PCL's 0.001)")
        .Range(0.0001, 1.0);
    v.Param("decimation", decimation,
            "segment every n-th pixel of every n-th row, then complete planes at full resolution")
        .Range(1, 8);
  }
};

struct DetectedPlane {
  Eigen::Vector4f coefficients;  // unit normal towards the sensor (d > 0)
  std::vector<int> inliers;
  std::vector<Eigen::Vector3f> hull;
  PlaneRole role = PlaneRole::kOther;
};

// Planes of a cloud with normals (organized: multi-plane segmentation;
// unorganized: seeded RANSAC on a sample), coplanar segments merged and
// completed with every point of the frame on them, largest first, each
// with a convex hull and a role. Exactly one plane is the support when any
// level plane exists. Up is the world's z with a camera pose whose world z
// is up (PoseIsGravityAligned), else the largest plane's normal. The level
// planes are those within horizontal_tolerance_deg of up with the sensor
// above them (vertical ones are walls). The support is the one nearest the
// camera along up, among those with at least a quarter of the largest
// level one's points (or a table well above a larger floor) that are not
// the tops of things standing on another of them (under 40 cm above it,
// over it, with under half its points); the farthest, 30 cm or more below
// it, is the floor. No absolute height is used: poses put the world's
// origin on the floor or on the table.
// "Up" from the data: false when a pose is given but its world z is not up.
// That is when no plane with 5 % of the largest one's points is level in
// the world frame, while two such planes share one normal at offsets 10 cm
// or more apart (floor and table, table and shelves): visual odometry's world is often the first
// camera's optical frame, y down.
bool PoseIsGravityAligned(const std::vector<DetectedPlane>& planes, const Eigen::Isometry3d& camera_to_world,
                          const PlaneDetectionOptions& options);

std::vector<DetectedPlane> DetectPlanes(const PointCloud& cloud,
                                        const std::optional<Eigen::Isometry3d>& camera_to_world,
                                        const PlaneDetectionOptions& options);

}  // namespace percas::annotators
