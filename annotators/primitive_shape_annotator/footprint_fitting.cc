#include "footprint_fitting.h"

#include <pcl/sample_consensus/ransac.h>
#include <pcl/sample_consensus/sac_model_circle.h>
#include <pcl/sample_consensus/sac_model_line.h>

#include <algorithm>

#include "common/plane_geometry.h"

namespace percas::annotators {
namespace {

// Inliers of the best model, or none when RANSAC finds no model.
pcl::Indices Ransac(const typename pcl::SampleConsensusModel<pcl::PointXYZ>::Ptr& model, float distance,
                    int iterations) {
  pcl::RandomSampleConsensus<pcl::PointXYZ> ransac(model, distance);
  ransac.setMaxIterations(iterations);
  pcl::Indices inliers;
  if (ransac.computeModel()) ransac.getInliers(inliers);
  return inliers;
}

}  // namespace

FootprintFit FitFootprint(const PointCloud& cloud, const std::vector<int>& indices, const Eigen::Vector4f& plane,
                          const FootprintOptions& o) {
  FootprintFit fit;
  if (indices.empty()) return fit;
  const PlaneFrame frame(plane);
  std::vector<float> heights;
  auto side = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  for (int i : indices) {
    const auto& p = cloud.positions()[static_cast<std::size_t>(i)];
    const Eigen::Vector3f q = frame.ToPlane(p);
    heights.push_back(q.z());
    const auto& n = cloud.has_normals() ? cloud.normals()[static_cast<std::size_t>(i)] : Eigen::Vector3f(0, 0, 0);
    if (n.allFinite() && std::abs(n.dot(frame.normal())) < o.side_normal_cos) {
      side->push_back(pcl::PointXYZ(q.x(), q.y(), 0.f));
    }
  }
  fit.height = TopHeight(heights);
  if (fit.height < o.flat_height) {
    fit.shape = FootprintShape::kFlat;
    return fit;
  }
  if (side->size() < 10) return fit;  // no side surface seen: a box top, most likely
  if (static_cast<int>(side->size()) > o.max_points) {
    // Even subsample: RANSAC cost grows with points, the ratios do not need them all.
    auto sampled = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
    const double step = static_cast<double>(side->size()) / o.max_points;
    for (int k = 0; k < o.max_points; ++k) sampled->push_back((*side)[static_cast<std::size_t>(k * step)]);
    side = sampled;
  }
  const auto total = static_cast<float>(side->size());

  auto circle = std::make_shared<pcl::SampleConsensusModelCircle2D<pcl::PointXYZ>>(side);
  circle->setRadiusLimits(0.01, 0.3);
  pcl::RandomSampleConsensus<pcl::PointXYZ> circle_ransac(circle, o.distance);
  circle_ransac.setMaxIterations(o.iterations);
  if (circle_ransac.computeModel()) {
    pcl::Indices inliers;
    circle_ransac.getInliers(inliers);
    Eigen::VectorXf coefficients, refined;
    circle_ransac.getModelCoefficients(coefficients);
    // RANSAC's three-point circle is noisy; least squares on its inliers is not.
    circle->optimizeModelCoefficients(inliers, coefficients, refined);
    fit.circle_ratio = static_cast<float>(inliers.size()) / total;
    if (refined.size() >= 3) {
      fit.center = Eigen::Vector2f(refined[0], refined[1]);
      fit.radius = refined[2];
    }
  }

  // Two lines: a box shows at most two side faces at once.
  const pcl::Indices first = Ransac(std::make_shared<pcl::SampleConsensusModelLine<pcl::PointXYZ>>(side),
                                    o.distance, o.iterations);
  std::vector<char> used(side->size(), 0);
  for (auto i : first) used[static_cast<std::size_t>(i)] = 1;
  auto rest = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  for (std::size_t k = 0; k < side->size(); ++k) {
    if (!used[k]) rest->push_back((*side)[k]);
  }
  std::size_t second = 0;
  if (rest->size() >= 2) {
    second = Ransac(std::make_shared<pcl::SampleConsensusModelLine<pcl::PointXYZ>>(rest), o.distance, o.iterations)
                 .size();
  }
  fit.line_ratio = static_cast<float>(first.size() + second) / total;
  fit.shape = fit.circle_ratio >= o.round_ratio * fit.line_ratio ? FootprintShape::kRound : FootprintShape::kBox;
  return fit;
}

}  // namespace percas::annotators
