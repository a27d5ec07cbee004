#include "primitive_fitting.h"

#include <pcl/sample_consensus/ransac.h>
#include <pcl/sample_consensus/sac_model_cylinder.h>
#include <pcl/sample_consensus/sac_model_sphere.h>

#include <cmath>
#include <numbers>

namespace percas::annotators {
namespace {

constexpr float kDegToRad = std::numbers::pi_v<float> / 180.f;

// An even sample of the finite points. With `side_of`, only points with a
// finite normal nearly perpendicular to it: a cylinder's caps are no part of
// its surface model.
std::vector<int> Sample(const PointCloud& cloud, const std::vector<int>& indices, int max_points,
                        const Eigen::Vector3f* side_of) {
  std::vector<int> usable;
  for (int i : indices) {
    const auto k = static_cast<std::size_t>(i);
    if (!PointCloud::IsValid(cloud.positions()[k])) continue;
    if (side_of) {
      if (!cloud.has_normals() || !cloud.normals()[k].allFinite()) continue;
      if (std::abs(cloud.normals()[k].dot(*side_of)) > 0.5f) continue;
    }
    usable.push_back(i);
  }
  if (static_cast<int>(usable.size()) <= max_points) return usable;
  std::vector<int> sample;
  const double step = static_cast<double>(usable.size()) / max_points;
  for (int k = 0; k < max_points; ++k) sample.push_back(usable[static_cast<std::size_t>(k * step)]);
  return sample;
}

pcl::PointCloud<pcl::PointXYZ>::Ptr Points(const PointCloud& cloud, const std::vector<int>& sample) {
  auto out = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  for (int i : sample) {
    const auto& p = cloud.positions()[static_cast<std::size_t>(i)];
    out->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  }
  return out;
}

struct Consensus {
  pcl::Indices inliers;
  Eigen::VectorXf coefficients;
};

// RANSAC with the model; nullopt when it finds none with enough coefficients.
std::optional<Consensus> Run(const pcl::SampleConsensusModel<pcl::PointXYZ>::Ptr& model, const PrimitiveFitOptions& o,
                             int coefficients) {
  pcl::RandomSampleConsensus<pcl::PointXYZ> ransac(model, o.distance);
  ransac.setMaxIterations(o.iterations);
  if (!ransac.computeModel()) return std::nullopt;
  Consensus out;
  ransac.getInliers(out.inliers);
  ransac.getModelCoefficients(out.coefficients);
  if (out.coefficients.size() < coefficients) return std::nullopt;
  return out;
}

}  // namespace

std::optional<ModelFit> FitSphere(const PointCloud& cloud, const std::vector<int>& indices,
                                  const PrimitiveFitOptions& o) {
  const auto sample = Sample(cloud, indices, o.max_points, nullptr);
  if (sample.size() < 10) return std::nullopt;
  auto model = std::make_shared<pcl::SampleConsensusModelSphere<pcl::PointXYZ>>(Points(cloud, sample));
  model->setRadiusLimits(o.min_radius, o.max_radius);
  const auto consensus = Run(model, o, 4);
  if (!consensus) return std::nullopt;
  const Eigen::VectorXf& c = consensus->coefficients;
  ModelFit fit;
  fit.model = PrimitiveModel::kSphere;
  fit.inlier_ratio = static_cast<float>(consensus->inliers.size()) / static_cast<float>(sample.size());
  fit.center = c.head<3>();
  fit.radius = c[3];
  return fit;
}

std::optional<ModelFit> FitCylinder(const PointCloud& cloud, const std::vector<int>& indices,
                                    const Eigen::Vector3f& up, const PrimitiveFitOptions& o) {
  const auto sample = Sample(cloud, indices, o.max_points, &up);
  if (sample.size() < 10) return std::nullopt;
  auto normals = std::make_shared<pcl::PointCloud<pcl::Normal>>();
  for (int i : sample) {
    const auto& n = cloud.normals()[static_cast<std::size_t>(i)];
    normals->push_back(pcl::Normal(n.x(), n.y(), n.z()));
  }
  auto model = std::make_shared<pcl::SampleConsensusModelCylinder<pcl::PointXYZ, pcl::Normal>>(Points(cloud, sample));
  model->setInputNormals(normals);
  // Kinect normals are off by ~10°: weight 0.1 would add 17 mm to every distance.
  model->setNormalDistanceWeight(0.02);
  model->setRadiusLimits(o.min_radius, o.max_radius);
  model->setAxis(up);
  model->setEpsAngle(o.axis_tolerance_deg * kDegToRad);
  const auto consensus = Run(model, o, 7);
  if (!consensus) return std::nullopt;
  const Eigen::VectorXf& c = consensus->coefficients;
  ModelFit fit;
  fit.model = PrimitiveModel::kCylinder;
  fit.inlier_ratio = static_cast<float>(consensus->inliers.size()) / static_cast<float>(sample.size());
  fit.center = c.head<3>();
  fit.axis = c.segment<3>(3).normalized();
  fit.radius = c[6];
  return fit;
}

}  // namespace percas::annotators
