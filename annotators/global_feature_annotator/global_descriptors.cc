#include "global_descriptors.h"

#include <pcl/features/esf.h>
#include <pcl/features/vfh.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>

#include <algorithm>
#include <stdexcept>

namespace percas::annotators {
namespace {

std::vector<float> Normalised(const float* bins, int count) {
  std::vector<float> out(bins, bins + count);
  double sum = 0;
  for (float b : out) sum += b;
  if (sum > 0) {
    for (float& b : out) b = static_cast<float>(b / sum);
  }
  return out;
}

}  // namespace

int DescriptorBins(GlobalDescriptorMethod method) noexcept {
  return method == GlobalDescriptorMethod::kVfh ? 308 : 640;
}

std::vector<float> ComputeGlobalDescriptor(const PointCloud& cloud, const std::vector<int>& indices,
                                           const GlobalDescriptorOptions& options) {
  const bool use_normals = options.method == GlobalDescriptorMethod::kVfh;
  if (use_normals && !cloud.has_normals()) throw std::invalid_argument("VFH needs normals: the cloud has none");
  std::vector<int> usable;
  usable.reserve(indices.size());
  for (int i : indices) {
    if (!PointCloud::IsValid(cloud.positions()[i])) continue;
    if (use_normals && !cloud.normals()[i].allFinite()) continue;
    usable.push_back(i);
  }
  if (usable.size() < 10) return {};
  const std::size_t step = (usable.size() + options.max_points - 1) / static_cast<std::size_t>(options.max_points);
  auto points = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  auto normals = pcl::make_shared<pcl::PointCloud<pcl::Normal>>();
  for (std::size_t k = 0; k < usable.size(); k += step) {
    const auto& p = cloud.positions()[usable[k]];
    points->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
    if (use_normals) {
      const auto& n = cloud.normals()[usable[k]];
      normals->push_back(pcl::Normal(n.x(), n.y(), n.z()));
    }
  }
  if (use_normals) {
    pcl::VFHEstimation<pcl::PointXYZ, pcl::Normal, pcl::VFHSignature308> vfh;
    vfh.setInputCloud(points);
    vfh.setInputNormals(normals);
    // VFH's features are pairs with the centroid: no neighbour search, but
    // PCL's Feature base insists on a search method.
    vfh.setSearchMethod(pcl::make_shared<pcl::search::KdTree<pcl::PointXYZ>>(false));
    pcl::PointCloud<pcl::VFHSignature308> out;
    vfh.compute(out);
    if (out.empty()) return {};
    return Normalised(out[0].histogram, 308);
  }
  pcl::ESFEstimation<pcl::PointXYZ, pcl::ESFSignature640> esf;
  esf.setInputCloud(points);
  pcl::PointCloud<pcl::ESFSignature640> out;
  esf.compute(out);
  if (out.empty()) return {};
  return Normalised(out[0].histogram, 640);
}

float HistogramDistance(const std::vector<float>& a, const std::vector<float>& b) {
  if (a.size() != b.size()) throw std::invalid_argument("histograms of different sizes");
  double d = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double s = a[i] + b[i];
    if (s > 0) d += (a[i] - b[i]) * (a[i] - b[i]) / s;
  }
  return static_cast<float>(std::clamp(d / 2, 0.0, 1.0));
}

}  // namespace percas::annotators
