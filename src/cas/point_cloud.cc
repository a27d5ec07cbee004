#include "percas/cas/point_cloud.h"

#include <limits>

namespace percas {
namespace {

const Eigen::Vector3f kNanPoint = Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());

}  // namespace

PointCloud::PointCloud(int width, int height) { Resize(width, height); }

void PointCloud::Resize(int width, int height) {
  width_ = width;
  height_ = height;
  const auto n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  positions_.resize(n, kNanPoint);
  if (!colors_.empty()) colors_.resize(n, Rgb{0, 0, 0});
  if (!normals_.empty()) normals_.resize(n, kNanPoint);
  if (!labels_.empty()) labels_.resize(n, 0);
  for (auto& [name, values] : attributes_) values.resize(n, 0.f);
}

std::vector<Rgb>& PointCloud::EnableColors() {
  colors_.resize(positions_.size(), Rgb{0, 0, 0});
  return colors_;
}

std::vector<Eigen::Vector3f>& PointCloud::EnableNormals() {
  normals_.resize(positions_.size(), kNanPoint);
  return normals_;
}

std::vector<std::uint32_t>& PointCloud::EnableLabels() {
  labels_.resize(positions_.size(), 0);
  return labels_;
}

std::vector<float>& PointCloud::Attribute(const std::string& name) {
  auto& values = attributes_[name];
  values.resize(positions_.size(), 0.f);
  return values;
}

const std::vector<float>* PointCloud::FindAttribute(const std::string& name) const {
  auto it = attributes_.find(name);
  return it == attributes_.end() ? nullptr : &it->second;
}

std::size_t PointCloud::CountValid() const noexcept {
  std::size_t n = 0;
  for (const auto& p : positions_) n += IsValid(p) ? 1 : 0;
  return n;
}

}  // namespace percas
