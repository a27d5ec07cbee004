#include "pcl_bridge.h"

namespace percas::annotators {

pcl::PointCloud<pcl::PointXYZ>::Ptr ToPclXyz(const PointCloud& cloud) {
  auto out = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  out->width = static_cast<std::uint32_t>(cloud.width());
  out->height = static_cast<std::uint32_t>(cloud.height());
  out->is_dense = false;
  out->points.resize(cloud.size());
  const auto& positions = cloud.positions();
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    out->points[i].x = positions[i].x();
    out->points[i].y = positions[i].y();
    out->points[i].z = positions[i].z();
  }
  return out;
}

}  // namespace percas::annotators
