#include "normal_estimation.h"

#include <pcl/features/integral_image_normal.h>
#include <pcl/features/normal_3d.h>
#include <pcl/search/kdtree.h>

#include <limits>

#include "pcl_bridge.h"

namespace percas::annotators {

void EstimateNormals(PointCloud& cloud, const NormalEstimationOptions& options) {
  const auto input = ToPclXyz(cloud);
  pcl::PointCloud<pcl::Normal> normals;
  if (cloud.organized()) {
    pcl::IntegralImageNormalEstimation<pcl::PointXYZ, pcl::Normal> estimator;
    estimator.setNormalEstimationMethod(estimator.AVERAGE_3D_GRADIENT);
    estimator.setMaxDepthChangeFactor(options.max_depth_change_factor);
    estimator.setNormalSmoothingSize(options.smoothing_size);
    estimator.setDepthDependentSmoothing(true);
    estimator.setBorderPolicy(estimator.BORDER_POLICY_MIRROR);  // keep normals at the image edge
    estimator.setInputCloud(input);
    estimator.compute(normals);
  } else {
    // k-NN needs finite points only; results are scattered back by index.
    auto finite = std::make_shared<pcl::Indices>();
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      if (PointCloud::IsValid(cloud.positions()[i])) finite->push_back(static_cast<int>(i));
    }
    pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> estimator;
    estimator.setInputCloud(input);
    estimator.setIndices(finite);
    estimator.setSearchMethod(std::make_shared<pcl::search::KdTree<pcl::PointXYZ>>());
    estimator.setKSearch(options.k_neighbours);
    estimator.setViewPoint(0.f, 0.f, 0.f);
    pcl::PointCloud<pcl::Normal> dense;
    estimator.compute(dense);
    pcl::Normal nan;
    nan.normal_x = nan.normal_y = nan.normal_z = nan.curvature = std::numeric_limits<float>::quiet_NaN();
    normals.points.assign(cloud.size(), nan);
    for (std::size_t k = 0; k < finite->size(); ++k) normals.points[(*finite)[k]] = dense.points[k];
  }

  auto& out = cloud.EnableNormals();
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const auto& n = normals.points[i];
    Eigen::Vector3f v(n.normal_x, n.normal_y, n.normal_z);
    // Integral images do not always flip towards the viewpoint.
    if (v.allFinite() && v.dot(cloud.positions()[i]) > 0) v = -v;
    out[i] = v;
  }
  // Integral-image gradients leave curvature undefined (NaN): only the
  // k-NN path has one to store.
  if (!cloud.organized()) {
    auto& curvature = cloud.Attribute("curvature");
    for (std::size_t i = 0; i < cloud.size(); ++i) curvature[i] = normals.points[i].curvature;
  }
}

}  // namespace percas::annotators
