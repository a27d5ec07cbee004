#include "color_graph.h"

#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>

#include "color_annotator/color_naming.h"

namespace percas::annotators {

ColorDataTerm::ColorDataTerm(const ColorModel& model) {
  const std::size_t n = model.labels.size();
  for (auto* column : {&mean_h_, &mean_s_, &mean_v_, &inv_hh_, &inv_hs_, &inv_hv_, &inv_ss_, &inv_sv_, &inv_vv_, &log_norm_}) {
    column->resize(n);
  }
  for (std::size_t l = 0; l < n; ++l) {
    const auto& label = model.labels[l];
    const Eigen::Matrix3d inv = label.covariance.inverse();
    const double hue = std::fmod(label.mean[0], 360.0);
    mean_h_[l] = static_cast<float>(hue < 0 ? hue + 360.0 : hue);
    mean_s_[l] = static_cast<float>(label.mean[1]);
    mean_v_[l] = static_cast<float>(label.mean[2]);
    inv_hh_[l] = static_cast<float>(inv(0, 0));
    inv_hs_[l] = static_cast<float>(2 * inv(0, 1));
    inv_hv_[l] = static_cast<float>(2 * inv(0, 2));
    inv_ss_[l] = static_cast<float>(inv(1, 1));
    inv_sv_[l] = static_cast<float>(2 * inv(1, 2));
    inv_vv_[l] = static_cast<float>(inv(2, 2));
    log_norm_[l] = static_cast<float>(0.5 * std::log(label.covariance.determinant()));
  }
}

void ColorDataTerm::Costs(float hue, float sat, float val, float* cost) const noexcept {
  // One column per coefficient, so that the loop over labels vectorises;
  // hue and the means lie in [0, 360).
  const int n = num_labels();
  for (int l = 0; l < n; ++l) {
    // The shortest signed angle without a branch: |d| or 360 − |d|, whose
    // sign flips when |d| > 180.
    const float d = hue - mean_h_[l], abs_d = std::fabs(d);
    const float dh = std::copysign(std::min(abs_d, 360.f - abs_d), (180.f - abs_d) * d);
    const float ds = sat - mean_s_[l], dv = val - mean_v_[l];
    const float q = inv_hh_[l] * dh * dh + inv_ss_[l] * ds * ds + inv_vv_[l] * dv * dv + inv_hs_[l] * dh * ds +
                    inv_hv_[l] * dh * dv + inv_sv_[l] * ds * dv;
    cost[l] = 0.5f * q + log_norm_[l];
  }
}

namespace {

float ColorDistance2(const Rgb& a, const Rgb& b) {
  const float dr = float(a[0]) - float(b[0]), dg = float(a[1]) - float(b[1]), db = float(a[2]) - float(b[2]);
  return dr * dr + dg * dg + db * db;
}

struct RawEdge {
  int a, b;
  float geometric;  // 1 or 1/√2 for diagonal pixels
};

std::vector<RawEdge> OrganizedEdgeSlots(const PointCloud& cloud, const std::vector<int>& points,
                                        const std::vector<int>& node_of, int neighborhood) {
  // Each node owns the slots of its forward neighbours (right, down, and
  // the two lower diagonals for 8), filled in parallel.
  const int per_node = neighborhood == 8 ? 4 : 2;
  std::vector<RawEdge> slots(points.size() * static_cast<std::size_t>(per_node), RawEdge{-1, -1, 0.f});
  const int w = cloud.width(), h = cloud.height();
  constexpr float kDiagonal = 0.70710678f;
  constexpr int kDu[4] = {1, 0, 1, -1}, kDv[4] = {0, 1, 1, 1};
  constexpr float kGeometric[4] = {1.f, 1.f, kDiagonal, kDiagonal};
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, points.size(), 8192), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t n = r.begin(); n != r.end(); ++n) {
      const int i = points[n];
      const int u = i % w, v = i / w;
      for (int j = 0; j < per_node; ++j) {
        const int uu = u + kDu[j], vv = v + kDv[j];
        if (uu < 0 || uu >= w || vv >= h) continue;
        const int m = node_of[static_cast<std::size_t>(vv * w + uu)];
        if (m >= 0) slots[n * static_cast<std::size_t>(per_node) + static_cast<std::size_t>(j)] = {static_cast<int>(n), m, kGeometric[j]};
      }
    }
  });
  return slots;  // empty slots (a < 0) included; BuildColorGraph skips them
}

// The elements i < n that `keep` accepts, as make(i), in order: counted per
// chunk, then filled, both in parallel.
template <class T, class Keep, class Make>
std::vector<T> CompactInOrder(std::size_t n, const Keep& keep, const Make& make) {
  constexpr std::size_t kChunk = 16384;
  const std::size_t chunks = (n + kChunk - 1) / kChunk;
  std::vector<std::size_t> offsets(chunks + 1, 0);
  tbb::parallel_for(std::size_t{0}, chunks, [&](std::size_t c) {
    std::size_t count = 0;
    for (std::size_t i = c * kChunk; i < std::min(n, (c + 1) * kChunk); ++i) count += keep(i) ? 1 : 0;
    offsets[c + 1] = count;
  });
  for (std::size_t c = 0; c < chunks; ++c) offsets[c + 1] += offsets[c];
  std::vector<T> out(offsets.back());
  tbb::parallel_for(std::size_t{0}, chunks, [&](std::size_t c) {
    std::size_t at = offsets[c];
    for (std::size_t i = c * kChunk; i < std::min(n, (c + 1) * kChunk); ++i) {
      if (keep(i)) out[at++] = make(i);
    }
  });
  return out;
}

std::vector<RawEdge> NearestNeighbourEdges(const PointCloud& cloud, const std::vector<int>& points, int k) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr xyz(new pcl::PointCloud<pcl::PointXYZ>);
  xyz->resize(points.size());
  for (std::size_t n = 0; n < points.size(); ++n) {
    const auto& p = cloud.positions()[static_cast<std::size_t>(points[n])];
    (*xyz)[n] = pcl::PointXYZ(p.x(), p.y(), p.z());
  }
  std::vector<RawEdge> edges;
  if (points.size() < 2) return edges;
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(xyz);
  const int want = std::min<int>(k + 1, static_cast<int>(points.size()));
  std::vector<std::vector<int>> found(points.size());
  tbb::parallel_for(std::size_t{0}, points.size(), [&](std::size_t n) {
    std::vector<float> d2;
    tree.nearestKSearch((*xyz)[n], want, found[n], d2);
  });
  for (std::size_t n = 0; n < points.size(); ++n) {
    for (int m : found[n]) {
      if (m == static_cast<int>(n)) continue;
      // Keep each pair once: from its smaller node, or from the node whose
      // list alone holds it.
      const auto& back = found[static_cast<std::size_t>(m)];
      const bool mutual = std::find(back.begin(), back.end(), static_cast<int>(n)) != back.end();
      if (mutual && m < static_cast<int>(n)) continue;
      edges.push_back({static_cast<int>(n), m, 1.f});
    }
  }
  return edges;
}

}  // namespace

ColorGraph BuildColorGraph(const PointCloud& cloud, const std::vector<int>& indices, const ColorModel& model,
                           const ColorGraphOptions& options, std::vector<int>& node_of) {
  ColorGraph graph;
  for (int i : indices) {
    if (PointCloud::IsValid(cloud.positions()[static_cast<std::size_t>(i)])) graph.points.push_back(i);
  }
  const int num_labels = model.size();
  LabelingProblem& problem = graph.problem;
  problem.num_labels = num_labels;
  // Potts smoothness: any label change between neighbours costs the edge's weight.
  problem.pair_cost.assign(static_cast<std::size_t>(num_labels) * num_labels, 1.f);
  for (int a = 0; a < num_labels; ++a) problem.pair_cost[static_cast<std::size_t>(a) * num_labels + a] = 0.f;
  std::vector<float> swap(static_cast<std::size_t>(num_labels) * num_labels);
  for (int a = 0; a < num_labels; ++a) {
    for (int b = 0; b < num_labels; ++b) swap[static_cast<std::size_t>(a) * num_labels + b] = static_cast<float>(model.swap_cost(a, b));
  }
  const std::size_t n = graph.points.size();
  problem.unary.resize(n * static_cast<std::size_t>(num_labels));
  const ColorDataTerm data(model);
  const auto& colors = cloud.colors();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t k = r.begin(); k != r.end(); ++k) {
      const Hsv hsv = ToHsv(colors[static_cast<std::size_t>(graph.points[k])]);
      float* cost = &problem.unary[k * static_cast<std::size_t>(num_labels)];
      data.Costs(hsv.h, hsv.s, hsv.v, cost);
      const int best = BestLabel(cost, num_labels);  // min_element's compare chain was most of this loop
      const float best_cost = cost[best];
      const float* swap_row = &swap[static_cast<std::size_t>(best) * num_labels];
      for (int l = 0; l < num_labels; ++l) cost[l] = std::min(swap_row[l] * (cost[l] - best_cost), options.max_data_cost);
    }
  });

  std::vector<RawEdge> raw;
  if (cloud.organized()) {
    for (std::size_t k = 0; k < n; ++k) node_of[static_cast<std::size_t>(graph.points[k])] = static_cast<int>(k);
    raw = OrganizedEdgeSlots(cloud, graph.points, node_of, options.neighborhood);
    for (int i : graph.points) node_of[static_cast<std::size_t>(i)] = -1;
  } else {
    raw = NearestNeighbourEdges(cloud, graph.points, options.k_neighbors);
  }
  if (raw.empty()) return graph;
  const float inv_contrast2 = 1.f / (2.f * options.contrast_sigma * options.contrast_sigma);
  const float inv_sigma2 = 1.f / (options.depth_sigma * options.depth_sigma);
  // Weights in parallel (two exponentials per pair), then the lists in order.
  std::vector<float> weight(raw.size(), 0.f), depth2(raw.size(), std::numeric_limits<float>::infinity());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, raw.size(), 8192), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t k = r.begin(); k != r.end(); ++k) {
      const auto& e = raw[k];
      if (e.a < 0) continue;
      const std::size_t pa = static_cast<std::size_t>(graph.points[e.a]), pb = static_cast<std::size_t>(graph.points[e.b]);
      depth2[k] = (cloud.positions()[pa] - cloud.positions()[pb]).squaredNorm() * inv_sigma2;
      weight[k] = options.smoothness * e.geometric * std::exp(-ColorDistance2(colors[pa], colors[pb]) * inv_contrast2) *
                  std::exp(-depth2[k]);
    }
  });
  graph.neighbours = CompactInOrder<std::pair<int, int>>(
      raw.size(), [&](std::size_t k) { return depth2[k] <= 9.f; },
      [&](std::size_t k) { return std::pair<int, int>(raw[k].a, raw[k].b); });
  const float min_weight = 1e-3f * options.smoothness;
  problem.edges = CompactInOrder<LabelingProblem::Edge>(
      raw.size(), [&](std::size_t k) { return weight[k] > min_weight; },
      [&](std::size_t k) { return LabelingProblem::Edge{raw[k].a, raw[k].b, weight[k]}; });
  return graph;
}

}  // namespace percas::annotators
