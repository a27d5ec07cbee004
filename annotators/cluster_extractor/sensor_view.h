#pragma once

#include <vector>

#include "percas/cas/point_cloud.h"

namespace percas::annotators {

// An unorganized cloud seen from its sensor (its points are in the sensor's
// frame, docs/pipelines.md): a virtual pinhole image of the points in front
// of it, each pixel the nearest point, a little coarser than one point per
// pixel over the points' angular extent (so that a dense surface leaves no
// empty pixels). Steps that reason in the image (what encloses a
// surface, which pixels neighbour it) run on it as on an organized cloud and
// map their pixels back.
class SensorView {
 public:
  // No image (empty()) when fewer than 1000 points lie in front of the sensor.
  explicit SensorView(const PointCloud& cloud);

  bool empty() const noexcept { return image_.size() == 0; }
  // Organized; position (and normal, where the cloud has them) of each
  // pixel's nearest point, NaN where no point falls.
  const PointCloud& image() const noexcept { return image_; }
  // The pixel a cloud point falls in, -1 for none.
  int PixelOf(int point) const { return empty() ? -1 : pixel_of_[static_cast<std::size_t>(point)]; }
  // The cloud point a pixel shows (its nearest), -1 for none.
  int PointAt(int pixel) const { return nearest_[static_cast<std::size_t>(pixel)]; }
  // The pixels whose nearest point is one of `points`; of each cluster.
  std::vector<int> PixelsOf(const std::vector<int>& points) const;
  std::vector<std::vector<int>> PixelsOf(const std::vector<std::vector<int>>& clusters) const;
  // Back to the cloud: every point in one of `pixels` that `excluded` does
  // not mark and that lies within tolerance · max(1, depth) of its pixel's
  // nearest point (the points behind it in the same ray are other surfaces).
  std::vector<int> PointsOf(const std::vector<int>& pixels, const std::vector<char>& excluded, float tolerance) const;

 private:
  const PointCloud& cloud_;
  PointCloud image_;
  std::vector<int> pixel_of_;  // per cloud point, -1 outside the image
  std::vector<int> nearest_;   // per pixel, -1 for none
  std::vector<int> front_;     // the points in front of the sensor
};

}  // namespace percas::annotators
