#pragma once

#include <Eigen/Geometry>
#include <vector>

namespace percas::annotators::identity {

// One object seen in this frame (sensor frame) and the remembered objects
// it may be (appearance-compatible), as the registration sees them.
struct MotionLandmark {
  Eigen::Vector3d seen = Eigen::Vector3d::Zero();   // sensor frame
  std::vector<Eigen::Vector3d> remembered;           // beliefs' frame: the positions it may be at
};

struct MotionOptions {
  double inlier_distance = 0.05;   // metres between a moved-in observation and its remembered place
  double max_turn = 0.35;          // radians the camera may turn between frames, about "up"
  double max_shift = 0.6;          // metres the camera may move between frames
  int min_inliers = 2;             // objects that must agree on the motion
};

struct MotionEstimate {
  bool ok = false;
  Eigen::Isometry3d sensor_to_beliefs = Eigen::Isometry3d::Identity();
  int inliers = 0;
  double rms = 0;  // metres, over the inliers
};

// The camera pose in the beliefs' frame that brings most seen objects onto
// remembered places, when the frames carry no camera pose. The support
// plane's normal fixes two of the rotation's three degrees of freedom
// (`up_sensor` is the plane normal in this frame, `up_beliefs` in the
// beliefs' frame); the turn about it and the shift come from pairs of
// objects (RANSAC, static objects agree and moved ones do not), refined by
// least squares on the agreeing ones. `prior` is the last frame's pose: the
// camera moves little between frames, which rules out symmetric
// arrangements' wrong solutions.
MotionEstimate EstimateSensorPose(const std::vector<MotionLandmark>& landmarks, const Eigen::Vector3d& up_sensor,
                                  const Eigen::Vector3d& up_beliefs, const Eigen::Isometry3d& prior,
                                  const MotionOptions& options = {});

}  // namespace percas::annotators::identity
