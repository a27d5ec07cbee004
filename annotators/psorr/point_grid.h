#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <unordered_map>
#include <vector>

namespace percas::annotators::psorr {

// Cells of one size over point indices, for neighbourhood queries:
// ForNeighbours visits the indices in the 27 cells around a point, so every
// point within one cell size of it (and some farther ones).
class PointGrid {
 public:
  PointGrid(const std::vector<Eigen::Vector3d>& points, const std::vector<int>& idx, double cell) : cell_(cell) {
    for (int i : idx) cells_[Key(points[static_cast<std::size_t>(i)])].push_back(i);
  }
  template <class F>
  void ForNeighbours(const Eigen::Vector3d& p, F&& f) const {
    const Eigen::Vector3i c = Cell(p);
    for (int dx = -1; dx <= 1; ++dx) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dz = -1; dz <= 1; ++dz) {
          const auto it = cells_.find(Pack(c + Eigen::Vector3i(dx, dy, dz)));
          if (it == cells_.end()) continue;
          for (int j : it->second) f(j);
        }
      }
    }
  }

 private:
  Eigen::Vector3i Cell(const Eigen::Vector3d& p) const { return (p / cell_).array().floor().cast<int>(); }
  static std::int64_t Pack(const Eigen::Vector3i& c) {
    return (static_cast<std::int64_t>(c.x() & 0x1fffff) << 42) | (static_cast<std::int64_t>(c.y() & 0x1fffff) << 21) |
           static_cast<std::int64_t>(c.z() & 0x1fffff);
  }
  std::int64_t Key(const Eigen::Vector3d& p) const { return Pack(Cell(p)); }
  double cell_;
  std::unordered_map<std::int64_t, std::vector<int>> cells_;
};

}  // namespace percas::annotators::psorr
