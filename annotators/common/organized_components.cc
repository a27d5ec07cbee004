#include "organized_components.h"

#include <algorithm>

#include "union_find.h"

namespace percas::annotators {

std::vector<std::vector<int>> OrganizedComponents(const PointCloud& cloud, const std::vector<char>& mask,
                                                  float tolerance) {
  const int w = cloud.width(), h = cloud.height();
  const auto& pts = cloud.positions();
  UnionFind sets(cloud.size());
  auto close = [&](std::size_t a, std::size_t b) {
    const float limit = tolerance * std::max(1.f, pts[a].z());
    return (pts[a] - pts[b]).squaredNorm() < limit * limit;
  };
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * w + u;
      if (!mask[i]) continue;
      // Right, down-left, down, down-right: each 8-neighbour pair once.
      const int du[] = {1, -1, 0, 1}, dv[] = {0, 1, 1, 1};
      for (int k = 0; k < 4; ++k) {
        const int nu = u + du[k], nv = v + dv[k];
        if (nu < 0 || nu >= w || nv >= h) continue;
        const std::size_t j = static_cast<std::size_t>(nv) * w + nu;
        if (mask[j] && close(i, j)) sets.Unite(i, j);
      }
    }
  }
  std::vector<std::vector<int>> components;
  std::vector<int> component_of(cloud.size(), -1);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (!mask[i]) continue;
    const std::size_t root = sets.Find(i);
    if (component_of[root] < 0) {
      component_of[root] = static_cast<int>(components.size());
      components.emplace_back();
    }
    components[static_cast<std::size_t>(component_of[root])].push_back(static_cast<int>(i));
  }
  return components;
}

}  // namespace percas::annotators
