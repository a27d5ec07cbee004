#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "identity_resolution/identity_resolver.h"

namespace percas::annotators::identity {

// One frame as the tracker needs it.
struct TrackerFrame {
  std::vector<Observation> observations;  // positions and orientations in the sensor frame
  std::optional<Eigen::Isometry3d> camera_to_world;
  // Without a camera pose: this frame's sensor frame into the previous
  // frame's, measured from image features (EstimateFeatureMotion), and the
  // residual of that fit in metres.
  std::optional<Eigen::Isometry3d> sensor_motion;
  double sensor_motion_rms = 0;
  const PointCloud* cloud = nullptr;      // for looking at remembered places; may be null
  std::optional<CameraIntrinsics> camera;
  std::int64_t stamp_ns = 0;
  std::int64_t frame_index = 0;
  std::string frame_id;
};

struct TrackedObservation {
  std::string identity;
  double probability = 1;
  bool is_new = false;
  // A piece of an object another hypothesis of the frame shows: it carries
  // that object's identity and does not change its belief.
  bool fragment = false;
  // The remembered objects it may be instead, most probable first, when
  // that is ambiguous (identity, probability); empty otherwise.
  std::vector<std::pair<std::string, double>> candidates;
};

struct TrackResult {
  std::vector<TrackedObservation> observations;  // per TrackerFrame observation
  std::vector<std::size_t> changed;              // indices into beliefs() to store
  std::vector<std::string> warnings;
  // Late merges this frame: (identity, the older identity it was found to
  // be). The first one's belief is gone from beliefs(); the second one's
  // is among `changed` and has taken its sightings.
  std::vector<std::pair<std::string, std::string>> folded;
  // Frames without a camera pose: whether the camera's motion was estimated
  // from the scene, and from how many objects.
  bool motion_estimated = false;
  int motion_inliers = 0;
};

// The belief state over a run: which long-lived object each observation
// is, new identities, and every remembered object's present / occluded /
// gone state. With camera poses beliefs live in the world frame; without,
// in the first frame's sensor frame, the camera's motion estimated from the
// objects themselves (EstimateSensorPose).
class IdentityTracker {
 public:
  // `mint` makes a new identity for a frame's stamp; by default
  // obj-<creation second>-<32 random bits>, unique across runs and robots.
  explicit IdentityTracker(ResolverParams params, std::function<std::string(std::int64_t stamp_ns)> mint = {});

  // A belief loaded from memory, before the first frame.
  void Remember(ObjectBelief belief);

  TrackResult Track(const TrackerFrame& frame);

  const std::vector<ObjectBelief>& beliefs() const noexcept { return beliefs_; }

 private:
  struct Placement {
    PositionFrame frame = PositionFrame::kWorld;
    Eigen::Isometry3d sensor_to_beliefs = Eigen::Isometry3d::Identity();
    bool known = true;  // false: no pose and no motion estimate; positions are a guess
    double translation_sigma = 0, rotation_sigma = 0;
  };
  Placement Place(const TrackerFrame& frame, const Eigen::MatrixXd& appearance, TrackResult& result);
  // Late merges; each returns whether it folded any. `changed`: the
  // identities to store, kept by name while folded beliefs go.
  bool FoldDuplicates(const std::vector<Observation>& observations, const std::vector<int>& belief_of,
                      const Eigen::MatrixXd& appearance, const std::vector<bool>& seen, TrackResult& result,
                      std::vector<std::string>& changed);
  bool FoldReturnedObjects(TrackResult& result, std::vector<std::string>& changed);
  void FoldInto(ObjectBelief& kept, ObjectBelief& dropped, TrackResult& result, std::vector<std::string>& changed);
  void EraseFolded(TrackResult& result, const std::vector<std::string>& changed);
  std::string Mint(std::int64_t stamp_ns);

  ResolverParams params_;
  std::function<std::string(std::int64_t)> mint_;
  std::mt19937_64 rng_;
  bool rng_seeded_ = false;
  std::vector<ObjectBelief> beliefs_;
  std::optional<Eigen::Isometry3d> odometry_;  // last sensor-to-beliefs estimate without poses
  std::optional<Eigen::Vector3d> up_beliefs_;   // support normal in the sensor-frame beliefs' frame
  bool warned_no_motion_ = false;
};

// The support plane's normal from the observations' boxes (their z axes),
// the majority's where several supports disagree.
std::optional<Eigen::Vector3d> UpOf(const std::vector<Eigen::Vector4d>& orientations);

}  // namespace percas::annotators::identity
