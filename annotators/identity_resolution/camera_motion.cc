#include "camera_motion.h"

#include <cmath>
#include <limits>
#include <numbers>

namespace percas::annotators::identity {

namespace {

double WrapAngle(double a) {
  while (a > std::numbers::pi) a -= 2 * std::numbers::pi;
  while (a < -std::numbers::pi) a += 2 * std::numbers::pi;
  return a;
}

struct Hypothesis {
  double yaw = 0;
  Eigen::Vector3d shift = Eigen::Vector3d::Zero();
};

struct Score {
  int inliers = 0;
  double squared = 0;
  bool Better(const Score& other) const {
    return inliers > other.inliers || (inliers == other.inliers && squared < other.squared);
  }
};

}  // namespace

MotionEstimate EstimateSensorPose(const std::vector<MotionLandmark>& landmarks, const Eigen::Vector3d& up_sensor,
                                  const Eigen::Vector3d& up_beliefs, const Eigen::Isometry3d& prior,
                                  const MotionOptions& options) {
  MotionEstimate out;
  if (landmarks.empty() || up_sensor.norm() < 1e-9 || up_beliefs.norm() < 1e-9) return out;
  const Eigen::Vector3d up = up_beliefs.normalized();
  const Eigen::Matrix3d align = Eigen::Quaterniond::FromTwoVectors(up_sensor.normalized(), up).toRotationMatrix();
  // A basis of the plane normal to "up", where the turn is measured.
  const Eigen::Vector3d e1 = up.unitOrthogonal(), e2 = up.cross(e1);
  const auto flat = [&](const Eigen::Vector3d& v) -> Eigen::Vector2d { return Eigen::Vector2d(v.dot(e1), v.dot(e2)); };
  const auto rotation = [&](double yaw) -> Eigen::Matrix3d { return Eigen::AngleAxisd(yaw, up).toRotationMatrix() * align; };
  std::vector<Eigen::Vector3d> aligned;
  aligned.reserve(landmarks.size());
  for (const auto& l : landmarks) aligned.push_back(align * l.seen);
  // The prior's turn about "up", as the same decomposition would give it.
  const Eigen::Vector2d prior_axis = flat(prior.linear() * align.transpose() * e1);
  const double prior_yaw = std::atan2(prior_axis.y(), prior_axis.x());

  const auto score = [&](const Hypothesis& h, std::vector<int>* nearest) {
    const Eigen::Matrix3d yaw = Eigen::AngleAxisd(h.yaw, up).toRotationMatrix();
    Score s;
    for (std::size_t i = 0; i < landmarks.size(); ++i) {
      const Eigen::Vector3d p = yaw * aligned[i] + h.shift;
      double best = std::numeric_limits<double>::infinity();
      int which = -1;
      for (std::size_t r = 0; r < landmarks[i].remembered.size(); ++r) {
        const double d = (p - landmarks[i].remembered[r]).squaredNorm();
        if (d < best) best = d, which = static_cast<int>(r);
      }
      const bool inlier = best <= options.inlier_distance * options.inlier_distance;
      if (inlier) {
        ++s.inliers;
        s.squared += best;
      }
      if (nearest) (*nearest)[i] = inlier ? which : -1;
    }
    return s;
  };
  const auto plausible = [&](const Hypothesis& h) {
    return std::abs(WrapAngle(h.yaw - prior_yaw)) <= options.max_turn &&
           (h.shift - prior.translation()).norm() <= options.max_shift;
  };

  Hypothesis best;
  Score best_score;
  bool found = false;
  const auto consider = [&](const Hypothesis& h) {
    if (!plausible(h)) return;
    const Score s = score(h, nullptr);
    if (!found || s.Better(best_score)) best = h, best_score = s, found = true;
  };
  for (std::size_t i = 0; i < landmarks.size(); ++i) {
    for (const Eigen::Vector3d& r : landmarks[i].remembered) {
      // One object: the turn of the last frame, the shift from the object.
      consider({prior_yaw, r - Eigen::AngleAxisd(prior_yaw, up).toRotationMatrix() * aligned[i]});
      for (std::size_t k = i + 1; k < landmarks.size(); ++k) {
        const Eigen::Vector2d seen = flat(aligned[k] - aligned[i]);
        if (seen.norm() < 0.05) continue;  // too close to give a direction
        for (const Eigen::Vector3d& s : landmarks[k].remembered) {
          const Eigen::Vector2d there = flat(s - r);
          if (std::abs(there.norm() - seen.norm()) > 2 * options.inlier_distance) continue;
          const double yaw = WrapAngle(std::atan2(there.y(), there.x()) - std::atan2(seen.y(), seen.x()));
          const Eigen::Matrix3d turn = Eigen::AngleAxisd(yaw, up).toRotationMatrix();
          consider({yaw, 0.5 * (r + s) - turn * 0.5 * (aligned[i] + aligned[k])});
        }
      }
    }
  }
  if (!found || best_score.inliers == 0) return out;

  // Least squares on the agreeing objects: the turn from the centred
  // in-plane vectors (2-D Procrustes), the shift from the centroids.
  for (int round = 0; round < 2; ++round) {
    std::vector<int> nearest(landmarks.size(), -1);
    score(best, &nearest);
    Eigen::Vector3d mean_a = Eigen::Vector3d::Zero(), mean_b = Eigen::Vector3d::Zero();
    int n = 0;
    for (std::size_t i = 0; i < landmarks.size(); ++i) {
      if (nearest[i] < 0) continue;
      mean_a += aligned[i];
      mean_b += landmarks[i].remembered[static_cast<std::size_t>(nearest[i])];
      ++n;
    }
    if (n == 0) break;
    mean_a /= n;
    mean_b /= n;
    Hypothesis refined = best;
    if (n >= 2) {
      double dot = 0, cross = 0;
      for (std::size_t i = 0; i < landmarks.size(); ++i) {
        if (nearest[i] < 0) continue;
        const Eigen::Vector2d a = flat(aligned[i] - mean_a);
        const Eigen::Vector2d b = flat(landmarks[i].remembered[static_cast<std::size_t>(nearest[i])] - mean_b);
        dot += a.dot(b);
        cross += a.x() * b.y() - a.y() * b.x();
      }
      refined.yaw = std::atan2(cross, dot);
    }
    refined.shift = mean_b - Eigen::AngleAxisd(refined.yaw, up).toRotationMatrix() * mean_a;
    const Score s = score(refined, nullptr);
    if (!plausible(refined) || best_score.Better(s)) break;
    best = refined;
    best_score = s;
  }
  out.inliers = best_score.inliers;
  out.rms = std::sqrt(best_score.squared / std::max(1, best_score.inliers));
  out.sensor_to_beliefs.linear() = rotation(best.yaw);
  out.sensor_to_beliefs.translation() = best.shift;
  out.ok = best_score.inliers >= options.min_inliers;
  return out;
}

}  // namespace percas::annotators::identity
