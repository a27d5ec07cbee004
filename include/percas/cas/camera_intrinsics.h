#pragma once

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
};

}  // namespace percas
