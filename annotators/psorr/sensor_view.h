#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <vector>

namespace percas::annotators::psorr {

// What the sensor (at the origin) measured along each ray: the nearest
// depth per bin of viewing direction (x/z, y/z in steps of `step`, about
// 2 pixels of a VGA Kinect). Built once per frame from all its points.
class SensorView {
 public:
  explicit SensorView(const std::vector<Eigen::Vector3d>& points, double step = 0.004);
  // A cloud's positions as they are (NaN where nothing was measured).
  explicit SensorView(const std::vector<Eigen::Vector3f>& points, double step = 0.004);
  // The nearest depth measured around p's ray (its bin and the 8 next to
  // it); 0 where nothing was measured.
  double Nearest(const Eigen::Vector3d& p) const;

 private:
  template <class Points>
  void Build(const Points& points);
  std::size_t Index(const Eigen::Vector3d& p) const;
  double step_;
  double u0_ = 0, v0_ = 0;
  int width_ = 0, height_ = 0;
  std::vector<float> nearest_;
};

}  // namespace percas::annotators::psorr
