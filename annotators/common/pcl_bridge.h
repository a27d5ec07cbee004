#pragma once

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "percas/cas/point_cloud.h"

namespace percas::annotators {

// Copies positions into a PCL cloud of the same width × height (NaNs kept,
// is_dense false), the form PCL's organized algorithms take.
pcl::PointCloud<pcl::PointXYZ>::Ptr ToPclXyz(const PointCloud& cloud);

}  // namespace percas::annotators
