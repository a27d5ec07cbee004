#include "pcl_bridge.h"

#include <pcl/console/print.h>

namespace percas::annotators {
namespace {

// PCL prints its algorithms' complaints ("RANSAC found no model") to
// stderr, between a run's progress lines. What matters to a user reaches
// the frame's warnings or the step's status instead. Every plugin that
// converts to PCL links this file, so loading it silences PCL's console.
const bool kPclConsoleQuiet = [] {
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
  return true;
}();

}  // namespace

pcl::PointCloud<pcl::PointXYZ>::Ptr ToPclXyz(const PointCloud& cloud) {
  static_cast<void>(kPclConsoleQuiet);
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
