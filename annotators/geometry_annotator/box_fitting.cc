#include "box_fitting.h"

#include <algorithm>

#include "common/plane_geometry.h"

namespace percas::annotators {

BoxFit FitBoxOnPlane(const PointCloud& cloud, const std::vector<int>& indices, const Eigen::Vector4f& plane) {
  BoxFit fit;
  if (indices.empty()) return fit;
  const PlaneFrame frame(plane);
  std::vector<Eigen::Vector2f> footprint;
  std::vector<float> heights;
  footprint.reserve(indices.size());
  heights.reserve(indices.size());
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int i : indices) {
    const Eigen::Vector3f& p = cloud.positions()[static_cast<std::size_t>(i)];
    sum += p.cast<double>();
    const Eigen::Vector3f q = frame.ToPlane(p);
    footprint.emplace_back(q.x(), q.y());
    heights.push_back(q.z());
  }
  fit.centroid = (sum / static_cast<double>(indices.size())).cast<float>();
  const float height = std::max(0.f, TopHeight(heights));

  const Rectangle2D rect = MinAreaRectangle(ConvexHull2D(std::move(footprint)));
  const Eigen::Vector3f x = (rect.axis.x() * frame.u() + rect.axis.y() * frame.v()).normalized();
  const Eigen::Vector3f z = frame.normal();
  const Eigen::Vector3f y = z.cross(x);
  Eigen::Matrix3f rotation;
  rotation << x, y, z;
  fit.orientation = Eigen::Quaternionf(rotation).normalized();
  fit.extent = Eigen::Vector3f(rect.size.x(), rect.size.y(), height);
  fit.position = frame.FromPlane(Eigen::Vector3f(rect.center.x(), rect.center.y(), height / 2));
  fit.volume_litres = static_cast<double>(fit.extent.prod()) * 1000.0;
  return fit;
}

BoxFit CompleteRoundFootprint(const BoxFit& fit, const Eigen::Vector4f& plane, const Eigen::Vector3f& center,
                              float radius) {
  if (!(radius > 0) || !center.allFinite()) return fit;
  // Seen from any side, a round object's width across the view is its full
  // diameter: a circle much wider than the points is a bad fit, not a
  // completion.
  if (2 * radius > 1.3f * std::max(fit.extent.x(), fit.extent.y()) + 0.01f) return fit;
  BoxFit out = fit;
  const PlaneFrame frame(plane);
  const Eigen::Vector3f c = frame.ToPlane(center);
  out.extent.x() = std::max(fit.extent.x(), 2 * radius);
  out.extent.y() = std::max(fit.extent.y(), 2 * radius);
  out.position = frame.FromPlane(Eigen::Vector3f(c.x(), c.y(), fit.extent.z() / 2));
  out.volume_litres = static_cast<double>(out.extent.prod()) * 1000.0;
  return out;
}

}  // namespace percas::annotators
