#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "percas/cas/camera_intrinsics.h"
#include "percas/cas/point_cloud.h"

namespace percas::annotators::identity {

struct FeatureMotionOptions {
  int max_features = 500;          // ORB keypoints per frame
  int detection_width = 640;       // keypoints are detected on the image shrunk to at most this wide (speed)
  int max_hamming = 64;            // descriptor distance (of 256 bits) beyond which nothing matches
  // Metres, plus inlier_depth_ratio of the point's range (or the
  // keypoints' own uncertainty across the view, when larger: small
  // images): about three of a structured-light sensor's depth deviations
  // at 1-2 m. Looser, RANSAC settles on motions biased towards none (a
  // wrong match or a noisy corner is absorbed instead of the true motion),
  // which drifts.
  double inlier_distance = 0.005;
  double inlier_depth_ratio = 0.003;
  int min_inliers = 8;
  int iterations = 200;            // RANSAC hypotheses (three matches each), at least
  int max_iterations = 2000;       // and at most, when few matches agree
};

// ORB keypoints of an organized coloured cloud, each with its 3-D point
// (sensor frame) and 256-bit descriptor. Keypoints without a valid point
// (no depth) are dropped.
struct SceneFeatures {
  std::vector<Eigen::Vector3f> points;
  std::vector<std::array<std::uint64_t, 4>> descriptors;
  // Radians one pixel of the image the keypoints were detected on spans
  // (1 / fx at that scale): keypoints are placed to about a pixel and a
  // half, so at range r their points are uncertain by 1.5 · pixel_angle · r
  // across the view.
  double pixel_angle = 0;
};

// `camera`: the cloud's pinhole; without one it is fitted from the cloud's
// points (EstimateIntrinsics).
SceneFeatures ExtractSceneFeatures(const PointCloud& cloud, const FeatureMotionOptions& options,
                                   const std::optional<CameraIntrinsics>& camera = std::nullopt);

struct FeatureMotion {
  bool ok = false;
  // Maps points of the current sensor frame into the previous one.
  Eigen::Isometry3d current_to_previous = Eigen::Isometry3d::Identity();
  int matches = 0;  // mutual nearest descriptors
  int inliers = 0;
  double rms = 0;   // metres, over the inliers
};

// The camera's motion between two frames from their features: mutual
// nearest descriptors, a rigid motion by RANSAC over triples of matches
// (Umeyama's least squares; objects that moved disagree and are outliers),
// refined on all inliers. Not ok with fewer than min_inliers agreeing
// matches (a blank wall, a scene that changed, a turn too far). Seeded:
// the same frames give the same motion.
FeatureMotion EstimateFeatureMotion(const SceneFeatures& previous, const SceneFeatures& current,
                                    const FeatureMotionOptions& options);

}  // namespace percas::annotators::identity
