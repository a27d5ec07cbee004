#include "identity_resolution/view_cut.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace percas::annotators::identity {

ViewCut CutOf(const PointCloud& cloud, const std::vector<int>& indices, const Eigen::Vector3f& up,
              const ViewCutOptions& options, const FrameViews& others) {
  ViewCut out;
  if (!cloud.organized() || indices.empty()) return out;
  const int w = cloud.width(), h = cloud.height();
  const auto& positions = cloud.positions();
  const bool knows_up = up.squaredNorm() > 0.5f;
  // Pixel coordinates once: one division per point, not one per pass.
  std::vector<std::pair<int, int>> pixels;
  pixels.reserve(indices.size());
  int u0 = w, v0 = h, u1 = -1, v1 = -1;
  float top = -std::numeric_limits<float>::infinity(), bottom = std::numeric_limits<float>::infinity();
  for (int index : indices) {
    const int v = index / w, u = index - v * w;
    pixels.emplace_back(u, v);
    u0 = std::min(u0, u), v0 = std::min(v0, v), u1 = std::max(u1, u), v1 = std::max(v1, v);
    const Eigen::Vector3f& p = positions[static_cast<std::size_t>(index)];
    if (knows_up && PointCloud::IsValid(p)) top = std::max(top, up.dot(p)), bottom = std::min(bottom, up.dot(p));
  }
  const double near_top = top - options.top_margin - options.top_share * (top - bottom);
  const auto at_top = [&](const Eigen::Vector3f& p) { return !knows_up || up.dot(p) >= near_top; };
  // The view's mask over its bounding box with a one-pixel frame, so that
  // the four neighbours of every view pixel are in it: most pixels are
  // inside the view, and that test is then four loads.
  const int stride = u1 - u0 + 3, rows = v1 - v0 + 3;
  std::vector<unsigned char> mask(static_cast<std::size_t>(stride) * static_cast<std::size_t>(rows), 0);
  const auto cell = [&](int u, int v) {
    return static_cast<std::size_t>(v - v0 + 1) * static_cast<std::size_t>(stride) + static_cast<std::size_t>(u - u0 + 1);
  };
  const auto in_mask = [&](int u, int v) { return u >= u0 && u <= u1 && v >= v0 && v <= v1 && mask[cell(u, v)] != 0; };
  for (const auto& [u, v] : pixels) mask[cell(u, v)] = 1;
  constexpr int kSteps[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
  const bool knows_others = knows_up && others.owner && others.tops && others.owner->size() == positions.size();
  // Another view at this one's depth, rising higher than this one's top.
  const auto higher_piece = [&](std::size_t q_index, const Eigen::Vector3f& p, const Eigen::Vector3f& q) {
    if (!knows_others) return false;
    const int k = (*others.owner)[q_index];
    return k >= 0 && k != others.self && static_cast<std::size_t>(k) < others.tops->size() &&
           std::abs(q.z() - p.z()) <= options.margin + options.depth_ratio * p.z() &&
           (*others.tops)[static_cast<std::size_t>(k)] > top + options.top_margin;
  };
  int rim = 0, hidden = 0, hidden_top = 0, beside_higher_top = 0;
  for (std::size_t n = 0; n < pixels.size(); ++n) {
    const auto [u, v] = pixels[n];
    const bool at_border = u <= 1 || v <= 1 || u >= w - 2 || v >= h - 2;
    const std::size_t c = cell(u, v);
    const bool inside = mask[c - 1] != 0 && mask[c + 1] != 0 && mask[c - static_cast<std::size_t>(stride)] != 0 &&
                        mask[c + static_cast<std::size_t>(stride)] != 0;
    if (inside && !at_border) continue;
    const Eigen::Vector3f& p = positions[static_cast<std::size_t>(indices[n])];
    if (!PointCloud::IsValid(p)) continue;
    if (at_border) {
      out.truncated = true;
      out.top_cut = out.top_cut || at_top(p);
    }
    if (inside) continue;
    bool bordered_nearer = false, bordered_higher = false;
    for (const auto& step : kSteps) {
      if (in_mask(u + step[0], v + step[1])) continue;
      // The first measured point beyond the rim, unless it is the view's own.
      for (int k = 1; k <= options.reach; ++k) {
        const int uu = u + k * step[0], vv = v + k * step[1];
        if (uu < 0 || vv < 0 || uu >= w || vv >= h || in_mask(uu, vv)) break;
        const std::size_t q_index = static_cast<std::size_t>(vv) * static_cast<std::size_t>(w) + static_cast<std::size_t>(uu);
        const Eigen::Vector3f& q = positions[q_index];
        if (!PointCloud::IsValid(q)) continue;
        bordered_nearer = bordered_nearer || q.z() < p.z() - options.margin - options.depth_ratio * p.z();
        bordered_higher = bordered_higher || higher_piece(q_index, p, q);
        break;
      }
    }
    ++rim;
    hidden += bordered_nearer;
    hidden_top += bordered_nearer && at_top(p);
    beside_higher_top += bordered_higher && at_top(p);
  }
  const auto enough = [&](int n) { return n >= options.min_occluded_rim && n >= options.min_occluded_share * rim; };
  out.occluded = enough(hidden);
  out.top_cut = out.top_cut || (out.occluded && enough(hidden_top)) || enough(beside_higher_top);
  return out;
}

ViewMap MapViews(const PointCloud& cloud, const std::vector<const std::vector<int>*>& views,
                 const std::vector<Eigen::Vector3f>& ups) {
  ViewMap out;
  out.owner.assign(cloud.organized() ? cloud.size() : 0, -1);
  out.tops.reserve(views.size());
  for (std::size_t k = 0; k < views.size(); ++k) {
    const Eigen::Vector3f& up = ups.at(k);
    const bool knows_up = up.squaredNorm() > 0.5f;
    float top = -std::numeric_limits<float>::infinity();
    for (int index : *views[k]) {
      if (index < 0 || static_cast<std::size_t>(index) >= cloud.size()) continue;
      const Eigen::Vector3f& p = cloud.positions()[static_cast<std::size_t>(index)];
      if (!out.owner.empty()) out.owner[static_cast<std::size_t>(index)] = static_cast<int>(k);
      if (knows_up && PointCloud::IsValid(p)) top = std::max(top, up.dot(p));
    }
    out.tops.push_back(top);
  }
  return out;
}

}  // namespace percas::annotators::identity
