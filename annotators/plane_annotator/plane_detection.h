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
  double horizontal_tolerance_deg = 15; // with a camera pose: how far from level a support may tilt
  double min_support_height = 0.3;      // with a camera pose: world z range of supports, metres
  double max_support_height = 1.6;
  double floor_max_height = 0.2;        // with a camera pose: horizontal planes below are the floor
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
    v.Param("min_support_height", min_support_height,
            "with a camera pose: lowest world height of a support, metres").Range(-10, 10);
    v.Param("max_support_height", max_support_height,
            "with a camera pose: highest world height of a support, metres").Range(-10, 10);
    v.Param("floor_max_height", floor_max_height,
            "with a camera pose: level planes below this world height are the floor").Range(-10, 10);
    v.Param("decimation", decimation,
            "segment every n-th pixel of every n-th row, then complete planes at full resolution")
        .Range(1, 8);
  }
  // Throws std::invalid_argument when the support heights contradict.
  void Validate() const;
};

struct DetectedPlane {
  Eigen::Vector4f coefficients;  // unit normal towards the sensor (d > 0)
  std::vector<int> inliers;
  std::vector<Eigen::Vector3f> hull;
  PlaneRole role = PlaneRole::kOther;
};

// Planes of a cloud with normals (organized: multi-plane segmentation;
// unorganized: seeded RANSAC on a sample),
// coplanar segments merged and completed with every point of the frame on
// them, largest first, each with a convex hull and a role. Exactly one plane is the support when any horizontal plane exists:
//  - with a camera pose whose world z is up (PoseIsGravityAligned): the
//    largest level plane whose world height lies in
//    [min_support_height, max_support_height] below the camera; level
//    planes under floor_max_height are the floor, vertical ones walls;
//  - without: the planes parallel to the largest one are the level ones;
//    the support is the one nearest the camera along that normal, among
//    those with at least a quarter of the largest one's points that are
//    not the tops of things standing on another of them (under 40 cm
//    above it, over it, with under half its points), and the farthest is
//    the floor.
// "Up" from the data: false when a pose is given but its world z is not up.
// That is when no plane with 5 % of the largest one's points is level in
// the world frame, while two such planes share one normal at offsets 10 cm
// or more apart (floor and table, table and shelves): visual odometry's world is often the first
// camera's optical frame, y down. DetectPlanes then assigns roles as
// without a pose (that shared normal is up, no absolute heights).
bool PoseIsGravityAligned(const std::vector<DetectedPlane>& planes, const Eigen::Isometry3d& camera_to_world,
                          const PlaneDetectionOptions& options);

std::vector<DetectedPlane> DetectPlanes(const PointCloud& cloud,
                                        const std::optional<Eigen::Isometry3d>& camera_to_world,
                                        const PlaneDetectionOptions& options);

}  // namespace percas::annotators
