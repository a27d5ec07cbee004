#include "multi_label_graph_cut.h"

// gcgraph.hpp is not self-contained: it needs core for uchar and CV_Assert.
#include <opencv2/core.hpp>
#include <opencv2/imgproc/detail/gcgraph.hpp>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <numeric>

#include "common/union_find.h"

namespace percas::annotators {
namespace {

// Incident edges of every node (compressed rows), built once per problem.
struct Adjacency {
  std::vector<int> offsets;     // node p's edges are entries [offsets[p], offsets[p+1])
  std::vector<int> neighbours;
  std::vector<float> weights;
  std::vector<float> weight_sums;  // Σ weights at p

  explicit Adjacency(const LabelingProblem& problem) {
    const int n = problem.num_nodes();
    offsets.assign(static_cast<std::size_t>(n) + 1, 0);
    for (const auto& e : problem.edges) {
      ++offsets[static_cast<std::size_t>(e.a) + 1];
      ++offsets[static_cast<std::size_t>(e.b) + 1];
    }
    for (int p = 0; p < n; ++p) offsets[p + 1] += offsets[p];
    neighbours.resize(static_cast<std::size_t>(offsets.back()));
    weights.resize(neighbours.size());
    weight_sums.assign(static_cast<std::size_t>(n), 0.f);
    std::vector<int> fill(offsets.begin(), offsets.end() - 1);
    for (const auto& e : problem.edges) {
      neighbours[fill[e.a]] = e.b;
      weights[fill[e.a]++] = e.weight;
      neighbours[fill[e.b]] = e.a;
      weights[fill[e.b]++] = e.weight;
      weight_sums[e.a] += e.weight;
      weight_sums[e.b] += e.weight;
    }
  }
};

// One binary move: node p is variable v (or -1 when it keeps its label);
// x_v = 1 gives it `to_label[v]`, x_v = 0 `from_label[v]`.
struct BinaryMove {
  std::vector<int> vertex_of;  // per node
  std::vector<int> nodes;      // per vertex
  std::vector<int> label0, label1;
};

// Solves binary moves: per vertex, whether it takes label1. Connected
// components of a move are independent cuts, solved in parallel. Keeps its
// buffers from move to move (fresh pages cost more than the cut here).
class MoveSolver {
 public:
  const std::vector<char>& Solve(const LabelingProblem& problem, const Adjacency& adj, const std::vector<int>& labels,
                                 const BinaryMove& move) {
    const std::size_t nv = move.nodes.size();
    cost0_.resize(nv);
    cost1_.resize(nv);
    for (std::size_t v = 0; v < nv; ++v) {
      const int p = move.nodes[v];
      cost0_[v] = problem.Unary(p, move.label0[v]);
      cost1_[v] = problem.Unary(p, move.label1[v]);
    }
    edges_.clear();
    components_.Reset(nv);
    has_edge_.assign(nv, 0);
    for (std::size_t v = 0; v < nv; ++v) {
      const int p = move.nodes[v];
      for (int k = adj.offsets[p]; k < adj.offsets[p + 1]; ++k) {
        const int q = adj.neighbours[k];
        const double w = adj.weights[k];
        const int vq = move.vertex_of[q];
        if (vq < 0) {  // a neighbour that keeps its label
          cost0_[v] += w * problem.Pair(move.label0[v], labels[q]);
          cost1_[v] += w * problem.Pair(move.label1[v], labels[q]);
          continue;
        }
        if (vq <= static_cast<int>(v)) continue;
        const double e00 = w * problem.Pair(move.label0[v], move.label0[vq]);
        const double e01 = w * problem.Pair(move.label0[v], move.label1[vq]);
        const double e10 = w * problem.Pair(move.label1[v], move.label0[vq]);
        const double e11 = w * problem.Pair(move.label1[v], move.label1[vq]);
        // E = e00 + (e10 - e00) x_p + (e11 - e10) x_q + (e01 + e10 - e00 - e11)(1 - x_p) x_q
        cost1_[v] += e10 - e00;
        cost1_[vq] += e11 - e10;
        const double cut = e01 + e10 - e00 - e11;  // >= 0 for a metric
        if (cut <= 0) continue;
        edges_.push_back({static_cast<int>(v), vq, cut});
        components_.Unite(v, static_cast<std::size_t>(vq));
        has_edge_[v] = has_edge_[static_cast<std::size_t>(vq)] = 1;
      }
    }
    take_.assign(nv, 0);
    // Group vertices and edges by component (counting sort); a vertex
    // without edges decides by itself.
    component_of_.assign(nv, -1);
    int num_components = 0;
    for (std::size_t v = 0; v < nv; ++v) {
      if (!has_edge_[v]) {
        take_[v] = cost1_[v] < cost0_[v];
        continue;
      }
      const std::size_t root = components_.Find(v);
      if (component_of_[root] < 0) component_of_[root] = num_components++;
      component_of_[v] = component_of_[root];
    }
    vertex_start_.assign(static_cast<std::size_t>(num_components) + 1, 0);
    edge_start_.assign(static_cast<std::size_t>(num_components) + 1, 0);
    for (std::size_t v = 0; v < nv; ++v) {
      if (component_of_[v] >= 0) ++vertex_start_[static_cast<std::size_t>(component_of_[v]) + 1];
    }
    for (const auto& e : edges_) ++edge_start_[static_cast<std::size_t>(component_of_[e.a]) + 1];
    for (int c = 0; c < num_components; ++c) {
      vertex_start_[c + 1] += vertex_start_[c];
      edge_start_[c + 1] += edge_start_[c];
    }
    grouped_vertices_.resize(static_cast<std::size_t>(vertex_start_.back()));
    grouped_edges_.resize(edges_.size());
    fill_v_.assign(vertex_start_.begin(), vertex_start_.end() - 1);
    fill_e_.assign(edge_start_.begin(), edge_start_.end() - 1);
    for (std::size_t v = 0; v < nv; ++v) {
      if (component_of_[v] >= 0) grouped_vertices_[fill_v_[component_of_[v]]++] = static_cast<int>(v);
    }
    for (const auto& e : edges_) grouped_edges_[fill_e_[component_of_[e.a]]++] = e;
    local_of_.resize(nv);
    tbb::parallel_for(0, num_components, [&](int c) { SolveComponent(c); });
    return take_;
  }

 private:
  struct CutEdge {
    int a, b;
    double capacity;
  };

  void SolveComponent(int c) {
    const int* vertices = &grouped_vertices_[vertex_start_[c]];
    const int num_vertices = vertex_start_[c + 1] - vertex_start_[c];
    const CutEdge* edges = &grouped_edges_[edge_start_[c]];
    const int num_edges = edge_start_[c + 1] - edge_start_[c];
    for (int i = 0; i < num_vertices; ++i) local_of_[vertices[i]] = i;
    // A fresh graph per cut: GCGraph::create only reserves, it does not clear.
    cv::detail::GCGraph<double> graph(static_cast<unsigned>(num_vertices), static_cast<unsigned>(2 * num_edges));
    for (int i = 0; i < num_vertices; ++i) graph.addVtx();
    for (int k = 0; k < num_edges; ++k) graph.addEdges(local_of_[edges[k].a], local_of_[edges[k].b], edges[k].capacity, 0.0);
    // A vertex in the sink segment (x = 1) pays the source capacity.
    for (int i = 0; i < num_vertices; ++i) graph.addTermWeights(i, cost1_[vertices[i]], cost0_[vertices[i]]);
    graph.maxFlow();
    for (int i = 0; i < num_vertices; ++i) take_[vertices[i]] = !graph.inSourceSegment(i);
  }

  std::vector<double> cost0_, cost1_;
  std::vector<CutEdge> edges_, grouped_edges_;
  UnionFind components_;
  std::vector<char> has_edge_, take_;
  std::vector<int> component_of_, vertex_start_, edge_start_, grouped_vertices_, fill_v_, fill_e_, local_of_;
};

// Energy change if the given nodes take new labels (each edge counted once).
double EnergyDelta(const LabelingProblem& problem, const Adjacency& adj, const std::vector<int>& labels,
                   const std::vector<int>& changed, const std::vector<int>& new_labels, std::vector<int>& scratch) {
  // scratch[p] = new label of a changed node, -1 otherwise.
  for (std::size_t i = 0; i < changed.size(); ++i) scratch[changed[i]] = new_labels[i];
  double delta = 0;
  for (std::size_t i = 0; i < changed.size(); ++i) {
    const int p = changed[i];
    const int lp = labels[p], np = new_labels[i];
    delta += problem.Unary(p, np) - problem.Unary(p, lp);
    for (int k = adj.offsets[p]; k < adj.offsets[p + 1]; ++k) {
      const int q = adj.neighbours[k];
      const int nq = scratch[q];
      if (nq >= 0 && q < p) continue;  // both changed: counted once, from the smaller node
      const double w = adj.weights[k];
      const int new_q = nq >= 0 ? nq : labels[q];
      delta += w * (problem.Pair(np, new_q) - problem.Pair(lp, labels[q]));
    }
  }
  for (int p : changed) scratch[p] = -1;
  return delta;
}

}  // namespace

double LabelingEnergy(const LabelingProblem& problem, const std::vector<int>& labels) {
  double e = 0;
  for (int p = 0; p < problem.num_nodes(); ++p) e += problem.Unary(p, labels[p]);
  for (const auto& edge : problem.edges) e += edge.weight * problem.Pair(labels[edge.a], labels[edge.b]);
  return e;
}

LabelingResult MinimizeLabeling(const LabelingProblem& problem, const LabelingOptions& options,
                                std::vector<int> initial) {
  const int n = problem.num_nodes();
  const int num_labels = problem.num_labels;
  LabelingResult result;
  if (initial.size() != static_cast<std::size_t>(n)) {
    initial.assign(static_cast<std::size_t>(n), 0);
    for (int p = 0; p < n; ++p) {
      const float* row = &problem.unary[static_cast<std::size_t>(p) * num_labels];
      initial[p] = static_cast<int>(std::min_element(row, row + num_labels) - row);
    }
  }
  result.labels = std::move(initial);
  result.initial_energy = result.energy = LabelingEnergy(problem, result.labels);
  if (n == 0 || num_labels < 2) return result;

  const Adjacency adj(problem);
  // Labels each node may take (bit l set), all unless candidate_labels limits them.
  const bool limited = options.candidate_labels > 0 && options.candidate_labels < num_labels && num_labels <= 32;
  std::vector<std::uint32_t> allowed;
  if (limited) {
    allowed.resize(static_cast<std::size_t>(n));
    std::vector<int> order(static_cast<std::size_t>(num_labels));
    for (int p = 0; p < n; ++p) {
      std::iota(order.begin(), order.end(), 0);
      std::partial_sort(order.begin(), order.begin() + options.candidate_labels, order.end(),
                        [&](int a, int b) { return problem.Unary(p, a) < problem.Unary(p, b); });
      std::uint32_t mask = 1u << result.labels[p];
      for (int k = 0; k < options.candidate_labels; ++k) mask |= 1u << order[static_cast<std::size_t>(k)];
      allowed[static_cast<std::size_t>(p)] = mask;
    }
  }
  auto may_take = [&](int p, int label) { return !limited || (allowed[static_cast<std::size_t>(p)] >> label & 1u); };
  const float max_pair = *std::max_element(problem.pair_cost.begin(), problem.pair_cost.end());
  std::vector<int>& labels = result.labels;
  std::vector<int> scratch(static_cast<std::size_t>(n), -1);
  MoveSolver solver;
  BinaryMove move;
  move.vertex_of.assign(static_cast<std::size_t>(n), -1);

  // Whether an expansion move to `alpha` may change node p.
  const auto can_expand = [&](int p, int alpha) {
    const int lp = labels[p];
    if (lp == alpha || !may_take(p, alpha)) return false;
    // Switching can save at most the node's edges' full pair cost.
    return !(problem.Unary(p, alpha) - problem.Unary(p, lp) > adj.weight_sums[p] * max_pair);
  };
  // Expansion: those labels per node (bit α), kept for its current label
  // and refreshed when that changes, so that a move's scan over the nodes
  // tests one bit instead of two data terms and a bound.
  const bool masks = options.method == MoveMethod::kExpansion && num_labels <= 32;
  std::vector<std::uint32_t> expandable(masks ? static_cast<std::size_t>(n) : 0);
  const auto refresh = [&](int p) {
    std::uint32_t m = 0;
    for (int alpha = 0; alpha < num_labels; ++alpha) {
      if (can_expand(p, alpha)) m |= 1u << alpha;
    }
    expandable[static_cast<std::size_t>(p)] = m;
  };
  if (masks) {
    for (int p = 0; p < n; ++p) refresh(p);
  }

  // Runs one move given how each node takes part; keeps it only when it lowers E.
  auto run_move = [&](auto&& classify) {
    move.nodes.clear();
    move.label0.clear();
    move.label1.clear();
    for (int p = 0; p < n; ++p) {
      int l0 = -1, l1 = -1;
      if (!classify(p, l0, l1)) continue;
      move.vertex_of[p] = static_cast<int>(move.nodes.size());
      move.nodes.push_back(p);
      move.label0.push_back(l0);
      move.label1.push_back(l1);
    }
    bool improved = false;
    if (!move.nodes.empty()) {
      const std::vector<char>& take = solver.Solve(problem, adj, labels, move);
      std::vector<int> changed, new_labels;
      for (std::size_t v = 0; v < move.nodes.size(); ++v) {
        const int target = take[v] ? move.label1[v] : move.label0[v];
        if (target != labels[move.nodes[v]]) {
          changed.push_back(move.nodes[v]);
          new_labels.push_back(target);
        }
      }
      if (!changed.empty()) {
        const double delta = EnergyDelta(problem, adj, labels, changed, new_labels, scratch);
        if (delta < -1e-9 * std::max(1.0, std::abs(result.energy))) {
          for (std::size_t i = 0; i < changed.size(); ++i) labels[changed[i]] = new_labels[i];
          if (masks) {
            for (int p : changed) refresh(p);
          }
          result.energy += delta;
          improved = true;
        }
      }
    }
    for (int p : move.nodes) move.vertex_of[p] = -1;
    return improved;
  };

  // A move repeated on an unchanged labelling finds nothing new (it is
  // optimal over all its choices), so each label (or pair) is skipped until
  // some other move has changed the labelling since it last ran.
  int moves = 0, last_improvement = -1;
  std::vector<int> last_run(static_cast<std::size_t>(num_labels) * num_labels, -1);
  auto stale = [&](std::size_t key) { return last_run[key] >= 0 && last_improvement <= last_run[key]; };
  auto record = [&](std::size_t key, bool improved_now) {
    last_run[key] = moves;
    if (improved_now) last_improvement = moves;
    ++moves;
    return improved_now;
  };
  for (int cycle = 0; cycle < options.max_cycles; ++cycle) {
    bool improved = false;
    if (options.method == MoveMethod::kExpansion) {
      for (int alpha = 0; alpha < num_labels; ++alpha) {
        const auto key = static_cast<std::size_t>(alpha);
        if (stale(key)) continue;
        improved |= record(key, run_move([&](int p, int& l0, int& l1) {
          const bool may = masks ? (expandable[static_cast<std::size_t>(p)] >> alpha & 1u) != 0 : can_expand(p, alpha);
          if (!may) return false;
          l0 = labels[p];
          l1 = alpha;
          return true;
        }));
      }
    } else {
      for (int alpha = 0; alpha < num_labels; ++alpha) {
        for (int beta = alpha + 1; beta < num_labels; ++beta) {
          const auto key = static_cast<std::size_t>(alpha) * num_labels + beta;
          if (stale(key)) continue;
          improved |= record(key, run_move([&](int p, int& l0, int& l1) {
            const int lp = labels[p];
            if (lp != alpha && lp != beta) return false;
            const int other = lp == alpha ? beta : alpha;
            if (!may_take(p, other)) return false;
            if (problem.Unary(p, other) - problem.Unary(p, lp) > adj.weight_sums[p] * max_pair) return false;
            l0 = alpha;
            l1 = beta;
            return true;
          }));
        }
      }
    }
    ++result.cycles;
    result.cycle_energies.push_back(result.energy);
    if (!improved) break;
  }
  // The running sum drifts by rounding; report the exact value.
  result.energy = LabelingEnergy(problem, labels);
  return result;
}

}  // namespace percas::annotators
