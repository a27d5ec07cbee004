#include "identity_resolution/identity_tracker.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "identity_resolution/camera_motion.h"

namespace percas::annotators::identity {

namespace {

// Radians by which the objects' motion estimate may differ from the image
// features' before the features are believed instead (about 3°).
constexpr double kMaxFeatureDisagreement = 0.05;

Eigen::Vector3d ZAxis(const Eigen::Vector4d& q) {
  return Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).normalized().toRotationMatrix().col(2);
}

Eigen::Vector4d Rotated(const Eigen::Matrix3d& r, const Eigen::Vector4d& q) {
  const Eigen::Quaterniond out(r * Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).normalized().toRotationMatrix());
  return Eigen::Vector4d(out.x(), out.y(), out.z(), out.w());
}

}  // namespace

std::optional<Eigen::Vector3d> UpOf(const std::vector<Eigen::Vector4d>& orientations) {
  if (orientations.empty()) return std::nullopt;
  std::vector<Eigen::Vector3d> axes;
  for (const auto& q : orientations) {
    if (q.allFinite() && q.norm() > 0.5) axes.push_back(ZAxis(q));
  }
  if (axes.empty()) return std::nullopt;
  // The axis most others agree with (within 20 degrees), then their mean.
  const double agree = std::cos(20.0 * std::numbers::pi / 180);
  std::size_t best = 0, best_count = 0;
  for (std::size_t i = 0; i < axes.size(); ++i) {
    std::size_t count = 0;
    for (const auto& a : axes) count += a.dot(axes[i]) >= agree;
    if (count > best_count) best = i, best_count = count;
  }
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const auto& a : axes) {
    if (a.dot(axes[best]) >= agree) sum += a;
  }
  return sum.normalized();
}

IdentityTracker::IdentityTracker(ResolverParams params, std::function<std::string(std::int64_t)> mint)
    : params_(params), mint_(std::move(mint)) {}

void IdentityTracker::Remember(ObjectBelief belief) { beliefs_.push_back(std::move(belief)); }

std::string IdentityTracker::Mint(std::int64_t stamp_ns) {
  if (mint_) return mint_(stamp_ns);
  if (!rng_seeded_) {
    rng_.seed(std::random_device{}());
    rng_seeded_ = true;
  }
  char text[32];
  std::snprintf(text, sizeof text, "obj-%08llx-%08llx",
                static_cast<unsigned long long>(stamp_ns / 1000000000) & 0xffffffffULL,
                static_cast<unsigned long long>(rng_()) & 0xffffffffULL);
  return text;
}

IdentityTracker::Placement IdentityTracker::Place(const TrackerFrame& frame, const Eigen::MatrixXd& appearance,
                                                  TrackResult& result) {
  Placement p;
  if (frame.camera_to_world) {
    p.frame = PositionFrame::kWorld;
    p.sensor_to_beliefs = *frame.camera_to_world;
    p.translation_sigma = params_.pose_noise_mm / 1000;
    p.rotation_sigma = params_.pose_noise_deg * std::numbers::pi / 180;
    return p;
  }
  p.frame = PositionFrame::kSensor;
  if (!params_.estimate_motion) {
    if (!warned_no_motion_) {
      result.warnings.push_back(
          "identity without camera poses and with estimate_motion off: objects are matched in the sensor frame, so "
          "every camera motion looks like the objects moving; give camera poses (poses.txt, a PCD VIEWPOINT)");
      warned_no_motion_ = true;
    }
    return p;
  }
  std::vector<Eigen::Vector4d> orientations;
  for (const auto& o : frame.observations) orientations.push_back(o.orientation);
  const std::optional<Eigen::Vector3d> up_sensor = UpOf(orientations);

  // The remembered objects the motion is measured against, and for each
  // seen object the places of those it may be.
  std::vector<std::size_t> landmarks;  // indices into beliefs_
  for (std::size_t j = 0; j < beliefs_.size(); ++j) {
    if (beliefs_[j].frame == PositionFrame::kSensor && beliefs_[j].state != ObjectState::kGone) landmarks.push_back(j);
  }
  if (!up_beliefs_) {
    std::vector<Eigen::Vector4d> remembered;
    for (std::size_t j : landmarks) remembered.push_back(beliefs_[j].orientation);
    up_beliefs_ = UpOf(remembered);
  }
  // The image features' motion since the last frame, when measured, predicts the pose.
  const bool hinted = frame.sensor_motion.has_value() && odometry_.has_value();
  const Eigen::Isometry3d prior =
      hinted ? Eigen::Isometry3d(*odometry_ * *frame.sensor_motion) : odometry_.value_or(Eigen::Isometry3d::Identity());
  // The pose is measured: by the objects, or by the features alone.
  const auto placed = [&](const Eigen::Isometry3d& pose, double rms) {
    p.sensor_to_beliefs = pose;
    p.translation_sigma = std::max(rms, params_.pose_noise_mm / 1000);
    p.rotation_sigma = params_.pose_noise_deg * std::numbers::pi / 180;
    odometry_ = pose;
    result.motion_estimated = true;
    return p;
  };
  const auto by_features = [&] {
    if (!up_beliefs_ && up_sensor) up_beliefs_ = prior.linear() * *up_sensor;
    return placed(prior, frame.sensor_motion_rms);
  };
  if (landmarks.empty()) {
    if (hinted) return by_features();
    // Nothing to measure against: the first frame defines the frame, and
    // after that the camera is where it last was.
    p.sensor_to_beliefs = prior;
    p.known = !odometry_ || frame.observations.empty();
    odometry_ = prior;
    if (!up_beliefs_ && up_sensor) up_beliefs_ = prior.linear() * *up_sensor;
    if (!p.known) result.warnings.push_back("no camera pose, and no remembered object to estimate the camera's motion from");
    return p;
  }
  // Per seen object the few remembered places nearest to where the last
  // pose puts it: the camera moves little between frames, and a table of
  // look-alikes would otherwise give the registration n^2 pairs to try.
  constexpr std::size_t kNearest = 4;
  std::vector<MotionLandmark> motion;
  std::vector<std::pair<double, const ObjectBelief*>> near;
  for (std::size_t i = 0; i < frame.observations.size(); ++i) {
    const Observation& o = frame.observations[i];
    MotionLandmark l;
    l.seen = o.position;
    const Eigen::Vector3d predicted = prior * o.position;
    near.clear();
    for (std::size_t j : landmarks) {
      if (appearance(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) <= params_.appearance_gate) {
        near.emplace_back((beliefs_[j].position - predicted).squaredNorm(), &beliefs_[j]);
      }
    }
    const std::size_t keep = std::min(kNearest, near.size());
    std::partial_sort(near.begin(), near.begin() + static_cast<std::ptrdiff_t>(keep), near.end(),
                      [](const auto& a, const auto& b) { return a.first < b.first; });
    for (std::size_t k = 0; k < keep; ++k) l.remembered.push_back(near[k].second->position);
    if (!l.remembered.empty()) motion.push_back(std::move(l));
  }
  MotionEstimate estimate;
  if (up_sensor && up_beliefs_) {
    MotionOptions options;
    options.inlier_distance = params_.motion_inlier_distance;
    options.min_inliers = params_.motion_min_objects;
    estimate = EstimateSensorPose(motion, *up_sensor, *up_beliefs_, prior, options);
  }
  result.motion_inliers = estimate.inliers;
  // With a feature motion, the objects' estimate (anchored to the remembered
  // places, so it does not drift) is taken only where it agrees with it.
  const auto agrees = [&](const Eigen::Isometry3d& pose) {
    const double turn = Eigen::AngleAxisd(pose.linear().transpose() * prior.linear()).angle();
    return (pose.translation() - prior.translation()).norm() <= params_.motion_inlier_distance && turn <= kMaxFeatureDisagreement;
  };
  if (estimate.ok && (!hinted || agrees(estimate.sensor_to_beliefs))) return placed(estimate.sensor_to_beliefs, estimate.rms);
  if (hinted) return by_features();
  p.sensor_to_beliefs = prior;
  p.known = frame.observations.empty();
  if (!p.known) {
    char text[320];
    std::snprintf(text, sizeof text,
                  "no camera pose, and the camera's motion could not be estimated from the scene (%d of %zu objects "
                  "agree with remembered ones, %d needed): this frame's identities rest on appearance alone; give "
                  "camera poses (poses.txt, a PCD VIEWPOINT) for reliable identity",
                  estimate.inliers, frame.observations.size(), params_.motion_min_objects);
    result.warnings.emplace_back(text);
  }
  return p;
}

TrackResult IdentityTracker::Track(const TrackerFrame& frame) {
  TrackResult result;
  // Appearance does not depend on the frame the positions are in.
  const Eigen::MatrixXd appearance = AppearanceMatrix(frame.observations, beliefs_, params_);
  const Placement placement = Place(frame, appearance, result);
  const Eigen::Isometry3d& to_beliefs = placement.sensor_to_beliefs;
  const auto uncertainty = [&](double range) {
    return 3 * (placement.translation_sigma + placement.rotation_sigma * range);
  };

  std::vector<Observation> observations = frame.observations;
  for (auto& o : observations) {
    const double range = o.position.norm();
    o.frame = placement.frame;
    o.position = to_beliefs * o.position;
    o.orientation = Rotated(to_beliefs.linear(), o.orientation);
    o.position_uncertainty = uncertainty(range);
  }
  // Without a pose the positions mean nothing: only appearance matches,
  // and only for objects without a look-alike.
  ResolverParams params = params_;
  if (!placement.known) params.position_gate = 1e-6;

  const std::size_t remembered = beliefs_.size();
  std::vector<PlaceView> places(remembered, PlaceView::kUnknown);
  const Eigen::Isometry3d to_camera = to_beliefs.inverse();
  for (std::size_t j = 0; j < remembered && placement.known && frame.cloud && frame.camera; ++j) {
    const ObjectBelief& b = beliefs_[j];
    if (b.frame != placement.frame || b.state == ObjectState::kGone) continue;
    const double range = (to_camera * b.position).norm();
    places[j] = CheckPlace(*frame.cloud, *frame.camera, to_camera, b.position, b.extent, b.orientation, uncertainty(range));
  }
  const Resolution resolution = Resolve(observations, beliefs_, places, params, &appearance);

  std::vector<bool> seen(remembered, false);
  result.observations.resize(observations.size());
  // Largest boxes first, so that a new object seen in pieces this frame is
  // minted from its largest piece and the others are found to be its
  // fragments.
  std::vector<std::size_t> order(observations.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return observations[a].extent.prod() > observations[b].extent.prod();
  });
  std::vector<int> belief_index(observations.size(), -1);  // per observation, once placed
  for (const std::size_t i : order) {
    const int match = resolution.belief_of[i];
    std::size_t index;
    TrackedObservation& out = result.observations[i];
    // A piece of an object another hypothesis of this frame was matched to
    // (an over-segmented view), or of a new object minted this frame from
    // a larger piece, is that object, not a new one.
    if (match < 0) {
      for (std::size_t k = 0; k < observations.size(); ++k) {
        // Unmatched and placed: new (a fragment keeps -1).
        const int other = resolution.belief_of[k] >= 0 ? resolution.belief_of[k] : belief_index[k];
        if (k == i || other < 0) continue;
        const ObjectBelief& b = beliefs_[static_cast<std::size_t>(other)];
        if (!IsFragmentOf(observations[i], observations[k], b)) continue;
        // A new object's size is only its largest piece's: a piece as large
        // as half of that is a second object beside it (look-alikes side
        // by side), not a part of it.
        const bool minted_here = resolution.belief_of[k] < 0;
        if (minted_here && observations[i].extent.prod() >= 0.5 * observations[k].extent.prod()) continue;
        out.identity = b.identity;
        out.probability = 0.5;
        out.fragment = true;
        break;
      }
      if (out.fragment) continue;
    }
    if (match >= 0) {
      index = static_cast<std::size_t>(match);
      seen[index] = true;
    } else {
      ObjectBelief fresh;
      fresh.identity = Mint(frame.stamp_ns);
      fresh.frame = placement.frame;
      beliefs_.push_back(std::move(fresh));
      index = beliefs_.size() - 1;
      out.is_new = true;
    }
    Observe(beliefs_[index], observations[i], frame.stamp_ns, frame.frame_index, frame.frame_id);
    belief_index[i] = static_cast<int>(index);
    result.changed.push_back(index);
    out.identity = beliefs_[index].identity;
    out.probability = resolution.probability[i];
    for (const Candidate& c : resolution.candidates[i]) {
      if (c.probability < 0.05) continue;
      out.candidates.emplace_back(beliefs_[static_cast<std::size_t>(c.belief)].identity, c.probability);
    }
    // Only itself, and sure of it: nothing to name.
    if (out.candidates.size() == 1 && out.candidates[0].first == out.identity && out.candidates[0].second >= 0.95) {
      out.candidates.clear();
    }
  }
  for (std::size_t k = 0; k < remembered; ++k) {
    ObjectBelief& b = beliefs_[k];
    if (seen[k] || b.frame != placement.frame) continue;
    const ObjectState before = b.state;
    if (places[k] == PlaceView::kEmpty || resolution.displaced[k]) {
      b.state = ObjectState::kGone;
    } else if (b.state == ObjectState::kPresent) {
      b.state = ObjectState::kOccluded;
    }
    if (b.state != before) result.changed.push_back(k);
  }
  if (params_.fold_returned) {
    std::vector<std::string> changed;  // identities: indices shift as folded beliefs go
    for (std::size_t index : result.changed) changed.push_back(beliefs_[index].identity);
    bool any = FoldDuplicates(observations, resolution.belief_of, appearance, seen, result, changed);
    any = FoldReturnedObjects(result, changed) || any;
    if (any) EraseFolded(result, changed);
  }
  return result;
}

bool IdentityTracker::FoldDuplicates(const std::vector<Observation>& observations, const std::vector<int>& belief_of,
                                     const Eigen::MatrixXd& appearance, const std::vector<bool>& seen, TrackResult& result,
                                     std::vector<std::string>& changed) {
  bool any = false;
  for (std::size_t y = 0; y < seen.size(); ++y) {
    if (seen[y] || beliefs_[y].identity.empty() || beliefs_[y].state == ObjectState::kGone) continue;
    for (std::size_t i = 0; i < observations.size(); ++i) {
      const int x = belief_of[i];
      if (x < 0 || static_cast<std::size_t>(x) == y || beliefs_[static_cast<std::size_t>(x)].identity.empty()) continue;
      ObjectBelief& other = beliefs_[static_cast<std::size_t>(x)];
      ObjectBelief& unseen = beliefs_[y];
      const Observation& o = observations[i];
      const double a = appearance(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(y));
      if (!Overlaps(o, unseen) || a > params_.look_alike_gate || IsAnotherObject(o, unseen, {}, params_, a) ||
          AppearanceDistance(ViewOf(other), unseen, params_) > params_.look_alike_gate) {
        continue;
      }
      // The view may be either, and stands where both stood: two look-alike
      // objects cannot share a place, so these are two identities of one
      // (an object first seen in two pieces, each taking one). The older
      // identity names it.
      const bool other_older = other.first_seen_ns <= unseen.first_seen_ns;
      FoldInto(other_older ? other : unseen, other_older ? unseen : other, result, changed);
      any = true;
      break;
    }
  }
  return any;
}

void IdentityTracker::FoldInto(ObjectBelief& kept, ObjectBelief& dropped, TrackResult& result,
                               std::vector<std::string>& changed) {
  Fold(kept, dropped);
  result.folded.emplace_back(dropped.identity, kept.identity);
  for (auto& t : result.observations) {
    if (t.identity == dropped.identity) t.identity = kept.identity, t.is_new = false;
    for (auto& candidate : t.candidates) {
      if (candidate.first == dropped.identity) candidate.first = kept.identity;
    }
  }
  changed.push_back(kept.identity);
  dropped.identity.clear();  // erased by EraseFolded
}

void IdentityTracker::EraseFolded(TrackResult& result, const std::vector<std::string>& changed) {
  beliefs_.erase(std::remove_if(beliefs_.begin(), beliefs_.end(), [](const ObjectBelief& b) { return b.identity.empty(); }),
                 beliefs_.end());
  result.changed.clear();
  for (std::size_t k = 0; k < beliefs_.size(); ++k) {
    if (std::find(changed.begin(), changed.end(), beliefs_[k].identity) != changed.end()) result.changed.push_back(k);
  }
}

bool IdentityTracker::FoldReturnedObjects(TrackResult& result, std::vector<std::string>& changed) {
  // `later` was never seen while `earlier` was, and came after it (a
  // belief folded this frame has no identity left and counts for nothing).
  const auto follows = [](const ObjectBelief& later, const ObjectBelief& earlier) {
    return !later.identity.empty() && !earlier.identity.empty() && later.frame == earlier.frame &&
           earlier.last_seen_ns < later.first_seen_ns;
  };
  bool any = false;
  for (std::size_t y = 0; y < beliefs_.size(); ++y) {
    ObjectBelief& young = beliefs_[y];
    if (young.identity.empty() || young.state != ObjectState::kPresent || young.sightings < params_.fold_min_sightings) {
      continue;
    }
    const Observation view = ViewOf(young);
    // The objects it may have been: look-alikes that were never seen while it was.
    std::vector<std::size_t> earlier;
    for (std::size_t x = 0; x < beliefs_.size(); ++x) {
      if (x != y && follows(young, beliefs_[x]) && AppearanceDistance(view, beliefs_[x], params_) <= params_.look_alike_gate) {
        earlier.push_back(x);
      }
    }
    if (earlier.size() != 1) continue;
    ObjectBelief& old = beliefs_[earlier[0]];
    // Seen to leave its place, and close in appearance; and no other
    // object that came after it may be it instead.
    if (old.state != ObjectState::kGone || AppearanceDistance(view, old, params_) > params_.moved_appearance_gate) continue;
    const Observation old_view = ViewOf(old);
    bool rival = false;
    for (std::size_t w = 0; w < beliefs_.size() && !rival; ++w) {
      rival = w != y && w != earlier[0] && follows(beliefs_[w], old) &&
              AppearanceDistance(old_view, beliefs_[w], params_) <= params_.look_alike_gate;
    }
    if (rival) continue;
    FoldInto(old, young, result, changed);
    any = true;
  }
  return any;
}

}  // namespace percas::annotators::identity
