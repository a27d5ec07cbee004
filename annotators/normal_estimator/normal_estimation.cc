#include "normal_estimation.h"

#include <pcl/features/integral_image_normal.h>
#include <pcl/features/normal_3d.h>
#include <pcl/kdtree/kdtree_flann.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <array>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "common/pcl_bridge.h"

namespace percas::annotators {

namespace {

// Summed-area tables of the six gradient channels (dx and dy, x y z each),
// (width+1) × (height+1), interleaved so that a window sum reads four
// cache lines rather than twenty-four. Doubles: float sums over 300k
// pixels lose the millimetre differences the normals are made of.
struct Gradients {
  double v[6];
};

class SummedGradients {
 public:
  SummedGradients(int width, int height)
      : width_(width + 1), table_(static_cast<std::size_t>(width + 1) * (height + 1), Gradients{}) {}
  Gradients* row(int y) { return table_.data() + static_cast<std::size_t>(y) * width_; }
  // Sums over pixels x0 <= x < x1, y0 <= y < y1.
  void Sum(int x0, int y0, int x1, int y1, Eigen::Vector3d& gx, Eigen::Vector3d& gy) const {
    const Gradients* t = table_.data();
    const Gradients& a = t[y1 * width_ + x1];
    const Gradients& b = t[y0 * width_ + x1];
    const Gradients& c = t[y1 * width_ + x0];
    const Gradients& d = t[y0 * width_ + x0];
    for (int k = 0; k < 3; ++k) {
      gx[k] = a.v[k] - b.v[k] - c.v[k] + d.v[k];
      gy[k] = a.v[3 + k] - b.v[3 + k] - c.v[3 + k] + d.v[3 + k];
    }
  }

 private:
  int width_;
  std::vector<Gradients> table_;
};

}  // namespace

void EstimateOrganizedNormals(PointCloud& cloud, float max_depth_change_factor, float smoothing_size) {
  const int w = cloud.width(), h = cloud.height();
  const auto& P = cloud.positions();
  const auto at = [&](int x, int y) -> const Eigen::Vector3f& { return P[static_cast<std::size_t>(y) * w + x]; };
  const auto continuous = [&](const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
    return PointCloud::IsValid(a) && PointCloud::IsValid(b) &&
           std::abs(a.z() - b.z()) <= max_depth_change_factor * std::min(a.z(), b.z());
  };

  // 1. Central differences along x and y (zero across discontinuities), and
  //    which pixels have continuous surface towards their right and lower
  //    neighbours.
  const std::size_t n_pixels = P.size();
  std::vector<Eigen::Vector3f> dx(n_pixels), dy(n_pixels);
  cv::Mat smooth(h, w, CV_8U);
  tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& rows) {
    for (int y = rows.begin(); y < rows.end(); ++y) {
      auto* out = smooth.ptr<std::uint8_t>(y);
      for (int x = 0; x < w; ++x) {
        const std::size_t i = static_cast<std::size_t>(y) * w + x;
        const auto& p = P[i];
        const bool right = x + 1 < w && continuous(p, at(x + 1, y));
        const bool down = y + 1 < h && continuous(p, at(x, y + 1));
        out[x] = PointCloud::IsValid(p) && (right || x + 1 == w) && (down || y + 1 == h) ? 255 : 0;
        dx[i] = dy[i] = Eigen::Vector3f::Zero();
        if (x > 0 && x + 1 < w && right && continuous(at(x - 1, y), p)) dx[i] = at(x + 1, y) - at(x - 1, y);
        if (y > 0 && y + 1 < h && down && continuous(at(x, y - 1), p)) dy[i] = at(x, y + 1) - at(x, y - 1);
      }
    }
  });
  // Distance (L1, pixels) from each pixel to the nearest invalid pixel or
  // discontinuity: the window may not reach past it.
  cv::Mat distance;
  cv::distanceTransform(smooth, distance, cv::DIST_L1, 3, CV_32F);

  // 2. Summed-area tables of the six difference channels: running sums
  //    along each row (rows in parallel), then down each column (column
  //    blocks in parallel).
  SummedGradients table(w, h);
  tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& rows) {
    for (int y = rows.begin(); y < rows.end(); ++y) {
      Gradients* out = table.row(y + 1);
      Gradients running{};
      const std::size_t base = static_cast<std::size_t>(y) * w;
      for (int x = 0; x < w; ++x) {
        for (int k = 0; k < 3; ++k) {
          running.v[k] += dx[base + x][k];
          running.v[3 + k] += dy[base + x][k];
        }
        out[x + 1] = running;
      }
    }
  });
  tbb::parallel_for(tbb::blocked_range<int>(1, w + 1, 64), [&](const tbb::blocked_range<int>& columns) {
    for (int y = 2; y <= h; ++y) {
      const Gradients* above = table.row(y - 1);
      Gradients* out = table.row(y);
      for (int x = columns.begin(); x < columns.end(); ++x) {
        for (int k = 0; k < 6; ++k) out[x].v[k] += above[x].v[k];
      }
    }
  });

  // 3. Per pixel: the window sums' cross product.
  auto& normals = cloud.EnableNormals();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const int half_max = std::max(1, static_cast<int>(smoothing_size / 2));
  tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& rows) {
    for (int y = rows.begin(); y < rows.end(); ++y) {
      const float* dist = distance.ptr<float>(y);
      for (int x = 0; x < w; ++x) {
        Eigen::Vector3f& n = normals[static_cast<std::size_t>(y) * w + x];
        const auto& p = at(x, y);
        const int half = std::min(half_max, static_cast<int>(dist[x]));
        if (!PointCloud::IsValid(p) || half < 1) {
          n = Eigen::Vector3f::Constant(nan);
          continue;
        }
        const int x0 = std::max(0, x - half), x1 = std::min(w, x + half + 1);
        const int y0 = std::max(0, y - half), y1 = std::min(h, y + half + 1);
        Eigen::Vector3d gx, gy;
        table.Sum(x0, y0, x1, y1, gx, gy);
        Eigen::Vector3d c = gx.cross(gy);
        const double norm = c.norm();
        if (!(norm > 0)) {
          n = Eigen::Vector3f::Constant(nan);
          continue;
        }
        c /= norm;
        if (c.dot(p.cast<double>()) > 0) c = -c;
        n = c.cast<float>();
      }
    }
  });
}

void EstimateNormals(PointCloud& cloud, const NormalEstimationOptions& options) {
  if (cloud.organized() && options.organized_method == OrganizedNormalMethod::kBoxGradient) {
    EstimateOrganizedNormals(cloud, options.max_depth_change_factor, options.smoothing_size);
    return;
  }
  const auto input = ToPclXyz(cloud);
  pcl::PointCloud<pcl::Normal> normals;
  if (cloud.organized()) {
    pcl::IntegralImageNormalEstimation<pcl::PointXYZ, pcl::Normal> estimator;
    estimator.setNormalEstimationMethod(estimator.AVERAGE_3D_GRADIENT);
    estimator.setMaxDepthChangeFactor(options.max_depth_change_factor);
    estimator.setNormalSmoothingSize(options.smoothing_size);
    estimator.setDepthDependentSmoothing(true);
    estimator.setBorderPolicy(estimator.BORDER_POLICY_MIRROR);  // keep normals at the image edge
    estimator.setInputCloud(input);
    estimator.compute(normals);
  } else {
    // k-NN on the finite points; one k-d tree, searched from both cores
    // (FLANN's searches on a built tree are read-only).
    // FLANN asserts (aborts the process) on coordinates whose squared
    // distances overflow; no sensor measures beyond 100 km, so such points
    // (a corrupt or hostile file) get no normal instead.
    constexpr float kMaxSearchableCoordinate = 1e5f;
    std::vector<int> finite;
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      const auto& p = cloud.positions()[i];
      if (PointCloud::IsValid(p) && p.cwiseAbs().maxCoeff() <= kMaxSearchableCoordinate) {
        finite.push_back(static_cast<int>(i));
      }
    }
    pcl::Normal nan;
    nan.normal_x = nan.normal_y = nan.normal_z = nan.curvature = std::numeric_limits<float>::quiet_NaN();
    normals.points.assign(cloud.size(), nan);
    if (!finite.empty()) {
      pcl::KdTreeFLANN<pcl::PointXYZ> tree;
      tree.setInputCloud(input, std::make_shared<pcl::Indices>(finite.begin(), finite.end()));
      const int k = std::max(3, options.k_neighbours);
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, finite.size(), 2048), [&](const tbb::blocked_range<std::size_t>& r) {
        pcl::Indices neighbours;
        std::vector<float> distances;
        for (std::size_t f = r.begin(); f < r.end(); ++f) {
          const auto i = static_cast<std::size_t>(finite[f]);
          if (tree.nearestKSearch((*input)[i], k, neighbours, distances) < 3) continue;
          Eigen::Vector4f plane;
          float curvature = 0.f;
          pcl::computePointNormal(*input, neighbours, plane, curvature);
          pcl::Normal& n = normals.points[i];
          n.normal_x = plane[0];
          n.normal_y = plane[1];
          n.normal_z = plane[2];
          n.curvature = curvature;
        }
      });
    }
  }

  auto& out = cloud.EnableNormals();
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const auto& n = normals.points[i];
    Eigen::Vector3f v(n.normal_x, n.normal_y, n.normal_z);
    // Integral images do not always flip towards the viewpoint.
    if (v.allFinite() && v.dot(cloud.positions()[i]) > 0) v = -v;
    out[i] = v;
  }
  // Integral-image gradients leave curvature undefined (NaN): only the
  // k-NN path has one to store.
  if (!cloud.organized()) {
    auto& curvature = cloud.Attribute("curvature");
    for (std::size_t i = 0; i < cloud.size(); ++i) curvature[i] = normals.points[i].curvature;
  }
}

}  // namespace percas::annotators
