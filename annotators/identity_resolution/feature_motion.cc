#include "identity_resolution/feature_motion.h"

#include "percas/cas/depth_cloud.h"

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include <Eigen/Geometry>
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>

namespace percas::annotators::identity {
namespace {

inline int Hamming(const std::array<std::uint64_t, 4>& a, const std::array<std::uint64_t, 4>& b) noexcept {
  return std::popcount(a[0] ^ b[0]) + std::popcount(a[1] ^ b[1]) + std::popcount(a[2] ^ b[2]) +
         std::popcount(a[3] ^ b[3]);
}

// Mutual nearest descriptors (current index, previous index) within
// max_distance: one pass over all pairs finds both directions' nearest.
// Also compiled for CPUs with POPCNT, chosen at load time: the x86-64
// baseline has none, and libgcc's popcount call was most of the matching.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
[[gnu::target_clones("popcnt", "default")]]
#endif
std::vector<std::pair<int, int>> MutualMatches(const SceneFeatures& current, const SceneFeatures& previous,
                                               int max_distance) {
  const std::size_t nc = current.descriptors.size(), np = previous.descriptors.size();
  std::vector<int> best_of_current(nc, -1), best_of_previous(np, -1);
  std::vector<int> distance_of_current(nc, max_distance + 1), distance_of_previous(np, max_distance + 1);
  for (std::size_t i = 0; i < nc; ++i) {
    const auto& a = current.descriptors[i];
    for (std::size_t j = 0; j < np; ++j) {
      const int d = Hamming(a, previous.descriptors[j]);
      if (d < distance_of_current[i]) {
        distance_of_current[i] = d;
        best_of_current[i] = static_cast<int>(j);
      }
      if (d < distance_of_previous[j]) {
        distance_of_previous[j] = d;
        best_of_previous[j] = static_cast<int>(i);
      }
    }
  }
  std::vector<std::pair<int, int>> matches;
  for (std::size_t i = 0; i < nc; ++i) {
    const int j = best_of_current[i];
    if (j >= 0 && best_of_previous[static_cast<std::size_t>(j)] == static_cast<int>(i)) matches.emplace_back(static_cast<int>(i), j);
  }
  return matches;
}

Eigen::Isometry3d Rigid(const Eigen::Matrix3Xd& current, const Eigen::Matrix3Xd& previous) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.matrix() = Eigen::umeyama(current, previous, false);
  return t;
}

}  // namespace

SceneFeatures ExtractSceneFeatures(const PointCloud& cloud, const FeatureMotionOptions& options,
                                   const std::optional<CameraIntrinsics>& camera) {
  SceneFeatures out;
  if (!cloud.organized() || !cloud.has_colors() || cloud.size() == 0) return out;
  const int w = cloud.width(), h = cloud.height();
  const cv::Mat rgb(h, w, CV_8UC3, const_cast<Rgb*>(cloud.colors().data()));
  cv::Mat grey, small;
  cv::cvtColor(rgb, grey, cv::COLOR_RGB2GRAY);
  const double scale = std::min(1.0, static_cast<double>(std::max(options.detection_width, 16)) / w);
  if (scale < 1.0) {
    cv::resize(grey, small, cv::Size(), scale, scale, cv::INTER_AREA);
  } else {
    small = grey;
  }
  // A low FAST threshold: tables and boxes of plain colours have few strong
  // corners. Four pyramid levels: with two, turns of 8° between frames lose
  // most matches.
  const cv::Ptr<cv::ORB> orb = cv::ORB::create(options.max_features, 1.2f, 4, 15, 0, 2, cv::ORB::HARRIS_SCORE, 31, 5);
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  orb->detectAndCompute(small, cv::noArray(), keypoints, descriptors);
  if (descriptors.empty() || descriptors.cols != 32) return out;
  if (const auto k = camera ? camera : EstimateIntrinsics(cloud); k && k->fx > 0) out.pixel_angle = 1.0 / (k->fx * scale);
  for (std::size_t k = 0; k < keypoints.size(); ++k) {
    // The nearest valid point around the keypoint: corners lie on depth
    // edges, where the object in front is what the corner belongs to.
    const int u0 = static_cast<int>(std::lround(keypoints[k].pt.x / scale));
    const int v0 = static_cast<int>(std::lround(keypoints[k].pt.y / scale));
    const Eigen::Vector3f* best = nullptr;
    for (int v = std::max(0, v0 - 1); v <= std::min(h - 1, v0 + 1); ++v) {
      for (int u = std::max(0, u0 - 1); u <= std::min(w - 1, u0 + 1); ++u) {
        const Eigen::Vector3f& p = cloud.positions()[static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u)];
        if (PointCloud::IsValid(p) && (best == nullptr || p.squaredNorm() < best->squaredNorm())) best = &p;
      }
    }
    if (best == nullptr) continue;
    std::array<std::uint64_t, 4> d{};
    std::memcpy(d.data(), descriptors.ptr<std::uint8_t>(static_cast<int>(k)), 32);
    out.points.push_back(*best);
    out.descriptors.push_back(d);
  }
  return out;
}

FeatureMotion EstimateFeatureMotion(const SceneFeatures& previous, const SceneFeatures& current,
                                    const FeatureMotionOptions& options) {
  FeatureMotion result;
  const std::vector<std::pair<int, int>> matches = MutualMatches(current, previous, options.max_hamming);
  result.matches = static_cast<int>(matches.size());
  if (result.matches < std::max(3, options.min_inliers)) return result;

  const auto cur = [&](int m) { return current.points[static_cast<std::size_t>(matches[static_cast<std::size_t>(m)].first)].cast<double>(); };
  const auto prev = [&](int m) { return previous.points[static_cast<std::size_t>(matches[static_cast<std::size_t>(m)].second)].cast<double>(); };
  const double per_metre = std::max(options.inlier_depth_ratio, 1.5 * std::max(previous.pixel_angle, current.pixel_angle));
  const auto tolerance = [&](const Eigen::Vector3d& p) { return options.inlier_distance + per_metre * p.norm(); };
  const auto inliers_of = [&](const Eigen::Isometry3d& t, std::vector<int>* inliers) {
    int count = 0;
    for (int m = 0; m < result.matches; ++m) {
      const Eigen::Vector3d p = prev(m);
      if ((t * cur(m) - p).norm() <= tolerance(p)) {
        ++count;
        if (inliers) inliers->push_back(m);
      }
    }
    return count;
  };

  std::mt19937 rng(20261222u);
  std::uniform_int_distribution<int> pick(0, result.matches - 1);
  int best_count = 0;
  Eigen::Isometry3d best = Eigen::Isometry3d::Identity();
  Eigen::Matrix3Xd a(3, 3), b(3, 3);
  // Enough hypotheses to draw three inliers with 99 % confidence at the
  // best inlier share found so far, within [iterations, max_iterations].
  int needed = options.max_iterations;
  for (int it = 0; it < needed; ++it) {
    const int s[3] = {pick(rng), pick(rng), pick(rng)};
    if (s[0] == s[1] || s[0] == s[2] || s[1] == s[2]) continue;
    bool consistent = true;
    for (int i = 0; i < 3 && consistent; ++i) {
      const int j = (i + 1) % 3;
      // A rigid motion keeps distances; and points too close together fix no rotation.
      const double dc = (cur(s[i]) - cur(s[j])).norm(), dp = (prev(s[i]) - prev(s[j])).norm();
      consistent = dp > 0.05 && std::abs(dc - dp) <= tolerance(prev(s[i])) + tolerance(prev(s[j]));
    }
    if (!consistent) continue;
    for (int i = 0; i < 3; ++i) {
      a.col(i) = cur(s[i]);
      b.col(i) = prev(s[i]);
    }
    const Eigen::Isometry3d t = Rigid(a, b);
    const int count = inliers_of(t, nullptr);
    if (count > best_count) {
      best_count = count;
      best = t;
      const double share = static_cast<double>(count) / result.matches;
      const double draws = std::log(0.01) / std::log(std::max(1e-12, 1.0 - share * share * share));
      needed = static_cast<int>(std::clamp(draws, static_cast<double>(options.iterations), static_cast<double>(options.max_iterations)));
    }
  }
  if (best_count < std::max(3, options.min_inliers)) {
    result.inliers = best_count;
    return result;
  }
  // Least squares on the inliers, twice (the set settles).
  std::vector<int> inliers;
  for (int round = 0; round < 2; ++round) {
    inliers.clear();
    inliers_of(best, &inliers);
    if (inliers.size() < 3) break;
    Eigen::Matrix3Xd from(3, static_cast<Eigen::Index>(inliers.size())), to(3, static_cast<Eigen::Index>(inliers.size()));
    for (std::size_t k = 0; k < inliers.size(); ++k) {
      from.col(static_cast<Eigen::Index>(k)) = cur(inliers[k]);
      to.col(static_cast<Eigen::Index>(k)) = prev(inliers[k]);
    }
    best = Rigid(from, to);
  }
  inliers.clear();
  result.inliers = inliers_of(best, &inliers);
  double sum = 0;
  for (int m : inliers) sum += (best * cur(m) - prev(m)).squaredNorm();
  result.rms = inliers.empty() ? 0.0 : std::sqrt(sum / static_cast<double>(inliers.size()));
  result.current_to_previous = best;
  result.ok = result.inliers >= options.min_inliers;
  return result;
}

}  // namespace percas::annotators::identity
