#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace percas {

using Rgb = std::array<std::uint8_t, 3>;

// A point cloud with named attributes (after Open3D): positions always,
// colours, normals and labels when present, and any further per-point float
// fields read from a file (e.g. "curvature") under their own names.
//
// Organized clouds keep width × height; point (u, v) is index v·width + u,
// and invalid measurements are NaN positions rather than removed points.
class PointCloud {
 public:
  PointCloud() = default;
  // Organized cloud of width × height NaN points; height 1 means unorganized.
  PointCloud(int width, int height);

  int width() const noexcept { return width_; }
  int height() const noexcept { return height_; }
  bool organized() const noexcept { return height_ > 1; }
  std::size_t size() const noexcept { return positions_.size(); }
  bool empty() const noexcept { return positions_.empty(); }

  // Resizes every attribute present; positions of new points are NaN.
  void Resize(int width, int height);

  std::vector<Eigen::Vector3f>& positions() noexcept { return positions_; }
  const std::vector<Eigen::Vector3f>& positions() const noexcept { return positions_; }

  bool has_colors() const noexcept { return !colors_.empty(); }
  std::vector<Rgb>& colors() noexcept { return colors_; }
  const std::vector<Rgb>& colors() const noexcept { return colors_; }
  // Adds the attribute (black) when absent and returns it.
  std::vector<Rgb>& EnableColors();

  bool has_normals() const noexcept { return !normals_.empty(); }
  std::vector<Eigen::Vector3f>& normals() noexcept { return normals_; }
  const std::vector<Eigen::Vector3f>& normals() const noexcept { return normals_; }
  std::vector<Eigen::Vector3f>& EnableNormals();

  bool has_labels() const noexcept { return !labels_.empty(); }
  std::vector<std::uint32_t>& labels() noexcept { return labels_; }
  const std::vector<std::uint32_t>& labels() const noexcept { return labels_; }
  std::vector<std::uint32_t>& EnableLabels();

  // Extra float attributes by name.
  const std::map<std::string, std::vector<float>>& attributes() const noexcept { return attributes_; }
  std::vector<float>& Attribute(const std::string& name);  // created (zeros) when absent
  const std::vector<float>* FindAttribute(const std::string& name) const;

  static bool IsValid(const Eigen::Vector3f& p) noexcept { return p.allFinite(); }
  std::size_t CountValid() const noexcept;

 private:
  int width_ = 0;
  int height_ = 0;
  std::vector<Eigen::Vector3f> positions_;
  std::vector<Rgb> colors_;
  std::vector<Eigen::Vector3f> normals_;
  std::vector<std::uint32_t> labels_;
  std::map<std::string, std::vector<float>> attributes_;
};

}  // namespace percas
