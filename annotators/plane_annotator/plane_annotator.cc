#include <algorithm>
#include <cstdio>
#include <string>

#include "percas/annotator/annotator_spec.h"
#include "percas/plugin.h"
#include "plane_detection.h"

namespace percas::annotators {

class PlaneAnnotator final : public Annotator {
 public:
  static void Declare(AnnotatorSpec<PlaneAnnotator>& spec) {
    spec.Doc("Planes of a cloud with normals (organized: region growing; unorganized: RANSAC), as "
             "percas.Plane scene annotations. One of "
             "them has role 'support': the surface objects stand on (see docs/annotators.md for how "
             "it is chosen, with and without a camera pose).");
    spec.Reads(View::kCloud).Reads(View::kNormals).Writes<Plane>();
    spec.Domain("percas.Plane.role", {"support", "floor", "wall", "other"});
    spec.Param("min_inliers", &PlaneAnnotator::min_inliers_, "smallest plane segment, points").Range(50, 1e7);
    spec.Param("angular_threshold_deg", &PlaneAnnotator::angular_threshold_deg_,
               "normals within this angle grow one segment").Range(0.5, 30);
    spec.Param("distance_threshold", &PlaneAnnotator::distance_threshold_, "metres").Range(0.001, 0.2);
    spec.Param("max_curvature", &PlaneAnnotator::max_curvature_,
               "points more curved than this start no plane (noisy far points need more than PCL's 0.001)")
        .Range(0.0001, 1.0);
    spec.Param("min_support_height", &PlaneAnnotator::min_support_height_,
               "with a camera pose: lowest world height of a support, metres").Range(-10, 10);
    spec.Param("max_support_height", &PlaneAnnotator::max_support_height_,
               "with a camera pose: highest world height of a support, metres").Range(-10, 10);
    spec.Param("floor_max_height", &PlaneAnnotator::floor_max_height_,
               "with a camera pose: level planes below this world height are the floor").Range(-10, 10);
    spec.Param("decimation", &PlaneAnnotator::decimation_,
               "segment every n-th pixel of every n-th row, then complete planes at full resolution")
        .Range(1, 8);
  }

  Status Open() override {
    if (min_support_height_ > max_support_height_) {
      return Status::Error("min_support_height is above max_support_height");
    }
    return Status::Ok();
  }

  Status Process(Cas& cas) override {
    PlaneDetectionOptions options;
    options.min_inliers = static_cast<int>(min_inliers_);
    options.angular_threshold_deg = angular_threshold_deg_;
    options.distance_threshold = distance_threshold_;
    options.max_curvature = max_curvature_;
    options.min_support_height = min_support_height_;
    options.max_support_height = max_support_height_;
    options.floor_max_height = floor_max_height_;
    options.decimation = static_cast<int>(decimation_);
    auto planes = DetectPlanes(cas.RequireCloud(), cas.camera_to_world(), options);
    // The same decision DetectPlanes made on these planes.
    const bool roles_from_pose = cas.camera_to_world() && PoseIsGravityAligned(planes, *cas.camera_to_world(), options);
    if (cas.camera_to_world() && !roles_from_pose) {
      const Eigen::Vector3d up = cas.camera_to_world()->linear() * planes.front().coefficients.head<3>().cast<double>();
      char text[200];
      std::snprintf(text, sizeof text,
                    "the camera pose's world z is not up (the large planes' shared normal is (%.2f, %.2f, %.2f) in "
                    "the world frame): plane roles were chosen from the data, without the pose",
                    up.x(), up.y(), up.z());
      cas.AddWarning(text);
    }
    if (std::none_of(planes.begin(), planes.end(), [](const DetectedPlane& p) { return p.role == PlaneRole::kSupport; })) {
      char text[240];
      std::snprintf(text, sizeof text, "no support plane among %zu planes of at least %lld points", planes.size(),
                    static_cast<long long>(min_inliers_));
      std::string message = text;
      if (!planes.empty() && roles_from_pose) {
        std::snprintf(text, sizeof text,
                      " (with the camera pose, supports are level planes %.2f-%.2f m high in the world frame)",
                      min_support_height_, max_support_height_);
        message += text;
      }
      cas.AddWarning(message + ": no object hypotheses on this frame");
    }
    for (auto& detected : planes) {
      Plane plane;
      plane.coefficients = detected.coefficients;
      plane.inlier_count = static_cast<std::int64_t>(detected.inliers.size());
      plane.hull = std::move(detected.hull);
      plane.role = detected.role;
      cas.Annotate(std::move(plane));
    }
    return Status::Ok();
  }

 private:
  std::int64_t min_inliers_ = 2000;
  std::int64_t decimation_ = 2;
  double angular_threshold_deg_ = 3.0;
  double distance_threshold_ = 0.02;
  double max_curvature_ = 0.01;
  double min_support_height_ = 0.3;
  double max_support_height_ = 1.6;
  double floor_max_height_ = 0.2;
};

PERCAS_REGISTER_ANNOTATOR(PlaneAnnotator, "PlaneAnnotator");

}  // namespace percas::annotators
