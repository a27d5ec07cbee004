#pragma once

#include "percas/types/feature_visitor.h"

namespace percas {

// Pinhole intrinsics of the depth/colour camera (registered images).
struct CameraIntrinsics {
  int width = 0;
  int height = 0;
  double fx = 0;
  double fy = 0;
  double cx = 0;
  double cy = 0;
  // Metres per depth unit: 0.001 for 16-bit millimetre depth images.
  double depth_scale = 0.001;

  // What the perceptual memory stores (and `percas describe` could show).
  void Serialize(FeatureVisitor& v) {
    v("width", width, "image width in pixels");
    v("height", height, "image height in pixels");
    v("fx", fx, "focal length along x, in pixels");
    v("fy", fy, "focal length along y, in pixels");
    v("cx", cx, "principal point x, in pixels");
    v("cy", cy, "principal point y, in pixels");
    v("depth_scale", depth_scale, "metres per depth unit");
  }
};

}  // namespace percas
