#include "flat_detection.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>

#include "common/organized_components.h"
#include "common/plane_geometry.h"

namespace percas::annotators {

std::vector<std::vector<int>> DetectFlatObjects(const PointCloud& cloud, const Eigen::Vector4f& plane,
                                                const std::vector<Eigen::Vector3f>& hull,
                                                const std::vector<char>& taken, const FlatObjectOptions& o) {
  std::vector<std::vector<int>> objects;
  if (!cloud.organized() || !cloud.has_colors()) return objects;
  const PlaneFrame frame(plane);
  const std::vector<Eigen::Vector2f> footprint = HullInPlane(frame, hull);

  // The near-plane points inside the hull, and the plane's colour model from
  // them. Rows are split between threads; most of the frame is table.
  std::vector<char> is_near(cloud.size(), 0);
  const int w = cloud.width();
  tbb::parallel_for(tbb::blocked_range<int>(0, cloud.height()), [&](const tbb::blocked_range<int>& rows) {
    for (std::size_t i = static_cast<std::size_t>(rows.begin()) * w; i < static_cast<std::size_t>(rows.end()) * w; ++i) {
      if (!taken.empty() && taken[i]) continue;
      const auto& p = cloud.positions()[i];
      if (!PointCloud::IsValid(p)) continue;
      const Eigen::Vector3f q = frame.ToPlane(p);
      if (std::abs(q.z()) > o.max_height) continue;
      // A flat object's top faces up like the plane; edges and side faces do not.
      if (cloud.has_normals() && cloud.normals()[i].allFinite() && cloud.normals()[i].dot(frame.normal()) < 0.85f) {
        continue;
      }
      is_near[i] = InsideConvexPolygon(footprint, Eigen::Vector2f(q.x(), q.y()));
    }
  });
  std::vector<int> near;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (is_near[i]) near.push_back(static_cast<int>(i));
  }
  if (near.size() < 50) return objects;
  auto rgb = [&](int i) {
    const auto& c = cloud.colors()[static_cast<std::size_t>(i)];
    return Eigen::Vector3d(c[0], c[1], c[2]);
  };
  // Median (per channel, from 256-bin histograms), then covariance of the
  // points near the median: objects are a minority of the plane and must
  // not widen its colour model.
  std::array<std::array<std::size_t, 256>, 3> histogram{};
  for (int i : near) {
    const auto& c = cloud.colors()[static_cast<std::size_t>(i)];
    for (int ch = 0; ch < 3; ++ch) ++histogram[ch][c[ch]];
  }
  Eigen::Vector3d median;
  for (int ch = 0; ch < 3; ++ch) {
    std::size_t seen = 0;
    int value = 0;
    while (value < 255 && seen + histogram[ch][value] <= near.size() / 2) seen += histogram[ch][value++];
    median[ch] = value;
  }
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  std::size_t n = 0;
  for (int i : near) {
    const Eigen::Vector3d c = rgb(i);
    if ((c - median).cwiseAbs().maxCoeff() > 40) continue;
    mean += c;
    covariance += c * c.transpose();
    ++n;
  }
  if (n < 50) return objects;
  mean /= static_cast<double>(n);
  covariance = covariance / static_cast<double>(n) - mean * mean.transpose();
  covariance += Eigen::Matrix3d::Identity() * 4.0;  // a floor: a perfectly uniform plane still has noise
  const Eigen::Matrix3d inverse = covariance.inverse();

  std::vector<char> mask(cloud.size(), 0);
  const double limit = static_cast<double>(o.min_distance) * o.min_distance;
  const double mean_norm2 = mean.squaredNorm();
  for (int i : near) {
    const Eigen::Vector3d c = rgb(i);
    const Eigen::Vector3d d = c - mean;
    if (d.dot(inverse * d) <= limit) continue;
    // The plane's own colour under less light is a shadow (an object's
    // foot, an arm), not an object: the colour lies on the line from black
    // to the plane's mean, within the plane's spread scaled to that
    // brightness.
    const double scale = mean_norm2 > 0 ? c.dot(mean) / mean_norm2 : 0.0;
    if (scale >= o.min_shadow_brightness && scale < 1.0) {
      const Eigen::Vector3d off_line = c - scale * mean;
      const Eigen::Matrix3d scaled = covariance * (scale * scale) + Eigen::Matrix3d::Identity() * 4.0;
      if (off_line.dot(scaled.inverse() * off_line) <= limit) continue;
    }
    mask[static_cast<std::size_t>(i)] = 1;
  }
  // A component touching a hypothesis is that object's base (below the
  // clusters' height band), not an object of its own.
  auto touches_taken = [&](const std::vector<int>& component) {
    if (taken.empty()) return false;
    const int h = cloud.height();
    for (int i : component) {
      const int u = i % w, v = i / w;
      for (int dv = -2; dv <= 2; ++dv) {
        for (int du = -2; du <= 2; ++du) {
          const int nu = u + du, nv = v + dv;
          if (nu >= 0 && nu < w && nv >= 0 && nv < h && taken[static_cast<std::size_t>(nv) * w + nu]) return true;
        }
      }
    }
    return false;
  };
  // Colour bins of the near points: texture recurs over the plane, an
  // object's colour covers only the object.
  const auto bin = [&](int i) {
    const auto& c = cloud.colors()[static_cast<std::size_t>(i)];
    return (c[0] >> 5) * 64 + (c[1] >> 5) * 8 + (c[2] >> 5);
  };
  std::vector<std::int64_t> plane_bins(512, 0);
  for (int i : near) ++plane_bins[bin(i)];
  // Colours that cover a large share of the plane are its texture.
  const double texture = o.max_plane_share * static_cast<double>(near.size());
  for (int i : near) {
    if (mask[static_cast<std::size_t>(i)] && static_cast<double>(plane_bins[bin(i)]) > texture) {
      mask[static_cast<std::size_t>(i)] = 0;
    }
  }
  // And a component whose main colour recurs on the rest of the plane
  // (beyond a third of the same share) is a patch of that texture.
  for (auto& component : OrganizedComponents(cloud, mask, o.tolerance)) {
    if (static_cast<int>(component.size()) < o.min_points || touches_taken(component)) continue;
    std::vector<std::int64_t> own(512, 0);
    for (int i : component) ++own[bin(i)];
    const auto main_bin = static_cast<std::size_t>(std::max_element(own.begin(), own.end()) - own.begin());
    const double rest = static_cast<double>(near.size() - component.size());
    const double elsewhere = static_cast<double>(plane_bins[main_bin] - own[main_bin]);
    if (rest > 0 && elsewhere / rest > o.max_plane_share / 3) continue;
    objects.push_back(std::move(component));
  }
  std::stable_sort(objects.begin(), objects.end(), [](const auto& a, const auto& b) { return a.size() > b.size(); });
  return objects;
}

}  // namespace percas::annotators
