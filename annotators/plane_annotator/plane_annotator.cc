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
    spec.Reads(View::kCloud).Reads(View::kNormals).ReadsOptional(View::kCameraPose).Writes<Plane>();
    spec.Domain<PlaneRole>("percas.Plane.role");
    spec.Options(&PlaneAnnotator::options_);
  }

  Status Process(Cas& cas) override {
    auto planes = DetectPlanes(cas.RequireCloud(), cas.camera_to_world(), options_);
    // The same decision DetectPlanes made on these planes.
    const bool roles_from_pose = cas.camera_to_world() && PoseIsGravityAligned(planes, *cas.camera_to_world(), options_);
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
                    static_cast<long long>(options_.min_inliers));
      std::string message = text;
      if (!planes.empty() && roles_from_pose) message += " (by the camera pose none is level with the camera above it)";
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
  PlaneDetectionOptions options_;
};

PERCAS_REGISTER_ANNOTATOR(PlaneAnnotator, "PlaneAnnotator");

}  // namespace percas::annotators
