#include "color_split.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <deque>
#include <map>
#include <numbers>
#include <numeric>

#include "common/union_find.h"

namespace percas::annotators {
namespace {

constexpr int kSeamBandSteps = 8;  // neighbour steps, about 1.5 cm at 1 m

struct RegionStats {
  int label = -1;
  std::size_t count = 0;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d sum_sq = Eigen::Matrix3d::Zero();
  Eigen::Vector3f min = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
  Eigen::Vector3f max = Eigen::Vector3f::Constant(std::numeric_limits<float>::lowest());

  void Add(const Eigen::Vector3f& p) {
    ++count;
    const Eigen::Vector3d d = p.cast<double>();
    sum += d;
    sum_sq += d * d.transpose();
    min = min.cwiseMin(p);
    max = max.cwiseMax(p);
  }
  void Merge(const RegionStats& o) {
    count += o.count;
    sum += o.sum;
    sum_sq += o.sum_sq;
    min = min.cwiseMin(o.min);
    max = max.cwiseMax(o.max);
  }
  // Width across the region's longest direction: the middle principal
  // extent, as the side of a uniform strip with that variance.
  double Width() const {
    if (count < 3) return 0;
    const Eigen::Vector3d mean = sum / static_cast<double>(count);
    const Eigen::Matrix3d cov = sum_sq / static_cast<double>(count) - mean * mean.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
    return std::sqrt(12.0 * std::max(0.0, eig.eigenvalues()[1]));
  }
  bool InsideOf(const RegionStats& o, float margin) const {
    return (min.array() >= o.min.array() - margin).all() && (max.array() <= o.max.array() + margin).all();
  }
};

// The surface on both sides of the boundary between two parts: a band of
// points a few neighbour steps deep on each side, cut into cells along the
// boundary. Each cell is judged on its own, because one boundary can run
// flush along one face and fold at a crease elsewhere (a smaller box on a
// bigger one), and averaging over it would hide the crease.
class Seam {
 public:
  explicit Seam(float cell_size) : cell_size_(cell_size) {}

  void Add(int side, const PointCloud& cloud, int point) {
    const Eigen::Vector3f& n = cloud.normals()[static_cast<std::size_t>(point)];
    if (!n.allFinite()) return;
    const Eigen::Vector3f& p = cloud.positions()[static_cast<std::size_t>(point)];
    Side& s = cells_[CellOf(p)].sides[side];
    s.normal_sum += (n.dot(p) > 0 ? -n : n).cast<double>();  // towards the sensor
    s.position_sum += p.cast<double>();
    ++s.count;
  }
  // Distances between neighbours across the boundary and beside it.
  void AddCrossing(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
    cells_[CellOf(0.5f * (a + b))].crossing.push_back((a - b).norm());
  }
  void AddWithin(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
    cells_[CellOf(0.5f * (a + b))].within.push_back((a - b).norm());
  }

  // Two objects meet where the surface folds inwards (a concave crease:
  // an object standing on or against another) or steps (one in front of
  // the other: neighbours across the boundary much further apart than
  // neighbours beside it). A convex edge or one smooth surface is one
  // object with colours on it. The boundary separates objects when enough
  // of its cells say so.
  bool SeparatesObjects(const ColorSplitOptions& options) {
    const double crease_cos = std::cos(options.crease_angle_deg * std::numbers::pi / 180.0);
    int judged = 0, separating = 0;
    for (auto& [key, cell] : cells_) {
      const Side& a = cell.sides[0];
      const Side& b = cell.sides[1];
      if (a.count < kMinCellPoints || b.count < kMinCellPoints) continue;
      ++judged;
      const Eigen::Vector3d na = a.normal_sum.normalized(), nb = b.normal_sum.normalized();
      const Eigen::Vector3d ca = a.position_sum / a.count, cb = b.position_sum / b.count;
      if (na.dot(nb) < crease_cos) {
        separating += (na - nb).dot(ca - cb) < 0;  // LCCP's convexity test, negated
      } else if (!cell.crossing.empty() && !cell.within.empty()) {
        separating += Median(cell.crossing) > std::max(options.step, 3.f * Median(cell.within));
      }
    }
    if (judged == 0) return true;  // too little contact to say: colour decides
    return separating >= options.min_separating_cells ||
           (separating > 0 && static_cast<float>(separating) >= options.min_separating_share * static_cast<float>(judged));
  }

 private:
  static constexpr int kMinCellPoints = 8;

  struct Side {
    Eigen::Vector3d normal_sum = Eigen::Vector3d::Zero();
    Eigen::Vector3d position_sum = Eigen::Vector3d::Zero();
    double count = 0;
  };
  struct Cell {
    Side sides[2];
    std::vector<float> crossing, within;
  };

  std::int64_t CellOf(const Eigen::Vector3f& p) const {
    const Eigen::Vector3i c = (p / cell_size_).array().floor().cast<int>();
    return (static_cast<std::int64_t>(c.x() & 0xFFFFF) << 40) | (static_cast<std::int64_t>(c.y() & 0xFFFFF) << 20) |
           static_cast<std::int64_t>(c.z() & 0xFFFFF);
  }
  static float Median(std::vector<float>& v) {
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    return v[v.size() / 2];
  }

  float cell_size_;
  std::map<std::int64_t, Cell> cells_;
};

}  // namespace

std::vector<std::vector<int>> SplitByColor(const PointCloud& cloud, const std::vector<int>& hypothesis,
                                           const ColorGraph& graph, const std::vector<int>& labels,
                                           const ColorSplitOptions& options) {
  const std::size_t n = graph.points.size();
  auto whole = [&] { return std::vector<std::vector<int>>{hypothesis}; };
  if (n == 0) return whole();
  const auto& positions = cloud.positions();

  // 1. Connected regions of one label.
  UnionFind same_label(n);
  for (const auto& [a, b] : graph.neighbours) {
    if (labels[a] == labels[b]) same_label.Unite(a, b);
  }
  std::vector<std::size_t> size(n, 0);
  for (std::size_t k = 0; k < n; ++k) ++size[same_label.Find(k)];

  // 2. Regions too small to be a part dissolve; the large ones grow into
  // them along neighbour pairs (breadth first, so each dissolved point goes
  // to the nearest large region in graph steps).
  std::vector<std::vector<int>> adjacency(n);
  for (const auto& [a, b] : graph.neighbours) {
    adjacency[a].push_back(b);
    adjacency[b].push_back(a);
  }
  const std::size_t min_points =
      std::max<std::size_t>(static_cast<std::size_t>(options.min_part_points),
                            static_cast<std::size_t>(options.min_part_ratio * static_cast<float>(hypothesis.size())));
  std::vector<int> region(n, -1);
  std::map<std::size_t, int> region_of_root;
  std::deque<int> frontier;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t root = same_label.Find(k);
    if (size[root] < min_points) continue;
    auto [it, added] = region_of_root.emplace(root, static_cast<int>(region_of_root.size()));
    region[k] = it->second;
    frontier.push_back(static_cast<int>(k));
  }
  if (region_of_root.size() < 2) return whole();
  while (!frontier.empty()) {
    const int k = frontier.front();
    frontier.pop_front();
    for (int m : adjacency[k]) {
      if (region[m] >= 0) continue;
      region[m] = region[k];
      frontier.push_back(m);
    }
  }

  // 3. Region statistics and contacts.
  const int num_regions = static_cast<int>(region_of_root.size());
  std::vector<RegionStats> stats(static_cast<std::size_t>(num_regions));
  for (const auto& [root, r] : region_of_root) stats[static_cast<std::size_t>(r)].label = labels[root];
  for (std::size_t k = 0; k < n; ++k) {
    if (region[k] >= 0) stats[static_cast<std::size_t>(region[k])].Add(positions[static_cast<std::size_t>(graph.points[k])]);
  }
  // In an organized cloud, a point with fewer neighbours than the grid
  // gives lies on the hypothesis' outline; its missing neighbour pairs
  // measure how much of a region borders the outside.
  std::size_t full_degree = 0;
  for (const auto& list : adjacency) full_degree = std::max(full_degree, list.size());
  std::vector<double> outside(static_cast<std::size_t>(num_regions), 0.0);
  if (cloud.organized()) {
    for (std::size_t k = 0; k < n; ++k) {
      if (region[k] >= 0) outside[static_cast<std::size_t>(region[k])] += static_cast<double>(full_degree - adjacency[k].size());
    }
  }
  Eigen::MatrixXd contacts = Eigen::MatrixXd::Zero(num_regions, num_regions);
  for (const auto& [a, b] : graph.neighbours) {
    const int ra = region[a], rb = region[b];
    if (ra >= 0 && rb >= 0 && ra != rb) {
      contacts(ra, rb) += 1;
      contacts(rb, ra) += 1;
    }
  }

  // 4. Merge until every remaining region is a part: touching regions of
  // one label are one part; a narrow or enclosed region joins its main
  // neighbour (smallest first, so a stripe joins before what it separates).
  UnionFind parts(static_cast<std::size_t>(num_regions));
  std::vector<bool> alive(static_cast<std::size_t>(num_regions), true);
  auto merge = [&](int into, int from) {
    stats[into].Merge(stats[from]);
    outside[into] += outside[from];
    contacts.row(into) += contacts.row(from);
    contacts.col(into) += contacts.col(from);
    contacts(into, into) = 0;
    contacts.row(from).setZero();
    contacts.col(from).setZero();
    alive[from] = false;
    parts.Unite(static_cast<std::size_t>(into), static_cast<std::size_t>(from));
  };
  for (bool changed = true; changed;) {
    changed = false;
    for (int a = 0; a < num_regions && !changed; ++a) {
      for (int b = a + 1; b < num_regions && !changed; ++b) {
        if (alive[a] && alive[b] && contacts(a, b) > 0 && stats[a].label == stats[b].label) {
          merge(a, b);
          changed = true;
        }
      }
    }
    if (changed) continue;
    std::vector<int> order;
    for (int r = 0; r < num_regions; ++r) {
      if (alive[r]) order.push_back(r);
    }
    if (order.size() < 2) break;
    std::sort(order.begin(), order.end(), [&](int a, int b) { return stats[a].count < stats[b].count; });
    for (int r : order) {
      Eigen::Index main = -1;
      if (contacts.row(r).maxCoeff(&main) <= 0) continue;  // touches no other part
      const int m = static_cast<int>(main);
      const bool narrow = stats[r].Width() < options.min_part_width;
      // Print lies inside what it is printed on: in an organized cloud it
      // hardly reaches the hypothesis' outline; otherwise its box lies in
      // its neighbour's. (A box test alone takes the fragment of a
      // neighbour of the same height for print.)
      const bool enclosed =
          cloud.organized()
              ? outside[r] < options.max_print_outline_share * (outside[r] + contacts.row(r).sum())
              : stats[r].InsideOf(stats[m], options.containment_margin);
      if (narrow || enclosed) {
        merge(m, r);
        changed = true;
        break;
      }
    }
  }

  // 5. With normals, colour boundaries where geometry shows no second
  // object (a box's printed front and its plain top; print on one face)
  // join their parts.
  if (cloud.has_normals()) {
    auto Position = [&](int k) -> const Eigen::Vector3f& { return positions[static_cast<std::size_t>(graph.points[k])]; };
    std::vector<int> part_of(n, -1), depth(n, -1);
    for (bool changed = true; changed;) {
      changed = false;
      for (std::size_t k = 0; k < n; ++k) {
        part_of[k] = region[k] < 0 ? -1 : static_cast<int>(parts.Find(static_cast<std::size_t>(region[k])));
      }
      std::map<std::pair<int, int>, std::vector<int>> seam_nodes;
      for (const auto& [a, b] : graph.neighbours) {
        if (part_of[a] < 0 || part_of[b] < 0 || part_of[a] == part_of[b]) continue;
        auto& nodes = seam_nodes[{std::min(part_of[a], part_of[b]), std::max(part_of[a], part_of[b])}];
        nodes.push_back(a);
        nodes.push_back(b);
      }
      for (const auto& [pair, seeds] : seam_nodes) {
        // Breadth first from the seam into both parts, kSeamBandSteps deep.
        Seam seam(options.seam_cell);
        std::deque<int> queue;
        std::vector<int> touched;
        for (int k : seeds) {
          if (depth[k] >= 0) continue;
          depth[k] = 0;
          queue.push_back(k);
          touched.push_back(k);
        }
        while (!queue.empty()) {
          const int k = queue.front();
          queue.pop_front();
          seam.Add(part_of[k] == pair.first ? 0 : 1, cloud, graph.points[k]);
          if (depth[k] == kSeamBandSteps) continue;
          for (int m : adjacency[k]) {
            if (part_of[m] != part_of[k]) {
              if (k < m && part_of[m] == (part_of[k] == pair.first ? pair.second : pair.first)) {
                seam.AddCrossing(Position(k), Position(m));
              }
              continue;
            }
            if (depth[m] >= 0) continue;
            seam.AddWithin(Position(k), Position(m));
            depth[m] = depth[k] + 1;
            queue.push_back(m);
            touched.push_back(m);
          }
        }
        for (int k : touched) depth[k] = -1;
        if (seam.SeparatesObjects(options)) continue;
        merge(pair.first, pair.second);
        changed = true;
        break;
      }
    }
  }

  // 6. The parts, largest first; points outside the graph go with the largest.
  std::map<std::size_t, std::vector<int>> by_part;
  for (std::size_t k = 0; k < n; ++k) {
    if (region[k] >= 0) by_part[parts.Find(static_cast<std::size_t>(region[k]))].push_back(graph.points[k]);
  }
  std::vector<std::vector<int>> out;
  for (auto& [part, points] : by_part) out.push_back(std::move(points));
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.size() > b.size(); });
  if (out.size() < 2) return whole();
  // Not in a part: points without a position (no graph node) and nodes no
  // large region reached.
  for (int i : hypothesis) {
    if (!PointCloud::IsValid(positions[static_cast<std::size_t>(i)])) out.front().push_back(i);
  }
  for (std::size_t k = 0; k < n; ++k) {
    if (region[k] < 0) out.front().push_back(graph.points[k]);
  }
  for (auto& part : out) std::sort(part.begin(), part.end());
  return out;
}

}  // namespace percas::annotators
