#include "multi_label_graph_cut.h"

// gcgraph.hpp is not self-contained: it needs core for uchar and CV_Assert.
#include <opencv2/core.hpp>
#include <opencv2/imgproc/detail/gcgraph.hpp>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <limits>
#include <numeric>

#include "common/union_find.h"

namespace percas::annotators {
namespace {

// Problems at least this large are solved in two parts at once (see MinimizeLabeling).
constexpr int kMinNodesToSplit = 50000;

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

// One binary move over the nodes [begin, end): node p is variable v;
// x_v = 1 gives it `label1[v]`, x_v = 0 `label0[v]`. Nodes outside the
// range, and inside it but not among `nodes`, keep their labels.
struct BinaryMove {
  int begin = 0, end = 0;
  std::vector<int> nodes;  // per vertex
  std::vector<int> label0, label1;
  // Per node of the whole problem: its vertex, or -1. Shared by the moves
  // of all parts; each part reads and writes only its own range.
  std::vector<int>* vertex_of = nullptr;

  int VertexOf(int p) const noexcept { return p >= begin && p < end ? (*vertex_of)[static_cast<std::size_t>(p)] : -1; }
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
        const int vq = move.VertexOf(q);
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
  // Partial sums over fixed chunks, added in order: parallel, and the same
  // rounding on any number of cores.
  constexpr std::size_t kChunk = 1 << 16;
  const auto nodes = static_cast<std::size_t>(problem.num_nodes());
  const std::size_t node_chunks = (nodes + kChunk - 1) / kChunk;
  const std::size_t edge_chunks = (problem.edges.size() + kChunk - 1) / kChunk;
  std::vector<double> sums(node_chunks + edge_chunks, 0.0);
  tbb::parallel_for(std::size_t{0}, sums.size(), [&](std::size_t c) {
    double e = 0;
    if (c < node_chunks) {
      for (std::size_t p = c * kChunk; p < std::min(nodes, (c + 1) * kChunk); ++p) {
        e += problem.Unary(static_cast<int>(p), labels[p]);
      }
    } else {
      const std::size_t begin = (c - node_chunks) * kChunk, end = std::min(problem.edges.size(), begin + kChunk);
      for (std::size_t k = begin; k < end; ++k) {
        const auto& edge = problem.edges[k];
        e += edge.weight * problem.Pair(labels[static_cast<std::size_t>(edge.a)], labels[static_cast<std::size_t>(edge.b)]);
      }
    }
    sums[c] = e;
  });
  double e = 0;
  for (double part : sums) e += part;
  return e;
}

namespace {

// The state of one minimisation: the labelling, which labels each node may
// move to, the parts a large problem is solved in, and a log of the nodes
// every accepted move changed.
//
// Two exact shortcuts make an expansion move cheap once the labelling has
// settled. A node whose data-term gap to α exceeds all its edges could
// save never takes part. And a move only re-solves the pieces of its graph
// near a node that changed since α last ran: a piece whose nodes and
// neighbours kept their labels is the same cut as then, and that cut's
// answer is already the labelling (an expansion's optimum is optimal again
// for the expansion from it).
//
// Large problems are cut in two parts of consecutive nodes (for an
// organized cloud, an upper and a lower band of the image), and each move
// is solved in both at once, each with the other's labels fixed. A part's
// move alone never raises E; together they can only disagree on the edges
// across the seam, so the joint move is kept when it lowers E and otherwise
// the better part's alone. Where the parts meet depends on the problem
// only, never on the cores, so results are the same on any machine.
class MoveMaker {
 public:
  MoveMaker(const LabelingProblem& problem, const LabelingOptions& options, std::vector<int>& labels)
      : problem_(problem),
        adj_(problem),
        labels_(labels),
        n_(problem.num_nodes()),
        num_labels_(problem.num_labels),
        max_pair_(*std::max_element(problem.pair_cost.begin(), problem.pair_cost.end())),
        scratch_(static_cast<std::size_t>(n_), -1),
        vertex_of_(static_cast<std::size_t>(n_), -1) {
    limited_ = options.candidate_labels > 0 && options.candidate_labels < num_labels_ && num_labels_ <= 32;
    if (limited_) FindCandidateLabels(options.candidate_labels);
    masks_ = options.method == MoveMethod::kExpansion && num_labels_ <= 32;
    if (masks_) {
      expandable_.resize(static_cast<std::size_t>(n_));
      tbb::parallel_for(tbb::blocked_range<int>(0, n_, 8192), [&](const tbb::blocked_range<int>& r) {
        for (int p = r.begin(); p != r.end(); ++p) Refresh(p);
      });
    }
    const int num_parts = n_ >= kMinNodesToSplit ? 2 : 1;
    parts_.resize(static_cast<std::size_t>(num_parts));
    const int split = num_parts == 1 ? n_ : SplitPoint();
    for (int i = 0; i < num_parts; ++i) {
      Part& part = parts_[static_cast<std::size_t>(i)];
      part.move.begin = i == 0 ? 0 : split;
      part.move.end = i == 0 ? split : n_;
      part.move.vertex_of = &vertex_of_;
      part.log_mark.assign(static_cast<std::size_t>(num_labels_), kNever);
    }
  }

  // One expansion move to α; true when it lowered E by `delta`.
  bool Expand(int alpha, double energy, double& delta) {
    return Run(alpha, energy, delta, [&](int p, int& l0, int& l1) {
      if (!(masks_ ? (expandable_[static_cast<std::size_t>(p)] >> alpha & 1u) != 0 : CanExpand(p, alpha))) return false;
      l0 = labels_[static_cast<std::size_t>(p)];
      l1 = alpha;
      return true;
    });
  }

  // One α-β swap move.
  bool Swap(int alpha, int beta, double energy, double& delta) {
    return Run(-1, energy, delta, [&](int p, int& l0, int& l1) {
      const int lp = labels_[static_cast<std::size_t>(p)];
      if (lp != alpha && lp != beta) return false;
      if (!CouldGain(p, lp, lp == alpha ? beta : alpha)) return false;
      l0 = alpha;
      l1 = beta;
      return true;
    });
  }

 private:
  static constexpr std::size_t kNever = std::numeric_limits<std::size_t>::max();

  struct Part {
    BinaryMove move;
    MoveSolver solver;
    std::vector<int> changed, new_labels;
    // Per label: the length of the change log when this part's last
    // expansion to it was kept as the labelling, or kNever.
    std::vector<std::size_t> log_mark;
  };

  bool MayTake(int p, int label) const noexcept {
    return !limited_ || (allowed_[static_cast<std::size_t>(p)] >> label & 1u);
  }

  // Whether node p, labelled `from`, could lower E by taking `to`: switching
  // can save at most its edges' full pair cost.
  bool CouldGain(int p, int from, int to) const noexcept {
    return MayTake(p, to) && !(problem_.Unary(p, to) - problem_.Unary(p, from) > adj_.weight_sums[p] * max_pair_);
  }

  // Whether an expansion move to α may change node p.
  bool CanExpand(int p, int alpha) const noexcept {
    const int lp = labels_[static_cast<std::size_t>(p)];
    return lp != alpha && CouldGain(p, lp, alpha);
  }

  // Those labels as a bit mask, kept per node and refreshed when its label
  // changes, so that a move tests one bit instead of two data terms and a bound.
  void Refresh(int p) noexcept {
    std::uint32_t m = 0;
    for (int alpha = 0; alpha < num_labels_; ++alpha) {
      if (CanExpand(p, alpha)) m |= 1u << alpha;
    }
    expandable_[static_cast<std::size_t>(p)] = m;
  }

  void FindCandidateLabels(int k) {
    allowed_.resize(static_cast<std::size_t>(n_));
    tbb::parallel_for(tbb::blocked_range<int>(0, n_, 8192), [&](const tbb::blocked_range<int>& r) {
      std::vector<int> order(static_cast<std::size_t>(num_labels_));
      for (int p = r.begin(); p != r.end(); ++p) {
        std::iota(order.begin(), order.end(), 0);
        std::partial_sort(order.begin(), order.begin() + k, order.end(),
                          [&](int a, int b) { return problem_.Unary(p, a) < problem_.Unary(p, b); });
        std::uint32_t mask = 1u << labels_[static_cast<std::size_t>(p)];
        for (int j = 0; j < k; ++j) mask |= 1u << order[static_cast<std::size_t>(j)];
        allowed_[static_cast<std::size_t>(p)] = mask;
      }
    });
  }

  // Where the second part starts: half the nodes, or with expansion masks,
  // half of the (node, label) pairs the first cycle's moves will take in,
  // which is closer to half of the work.
  int SplitPoint() const {
    if (!masks_) return n_ / 2;
    std::uint64_t total = 0;
    for (std::uint32_t m : expandable_) total += static_cast<std::uint64_t>(std::popcount(m));
    std::uint64_t sum = 0;
    int p = 0;
    while (p < n_ - 1 && 2 * sum < total) sum += static_cast<std::uint64_t>(std::popcount(expandable_[static_cast<std::size_t>(p++)]));
    return std::clamp(p, 1, n_ - 1);
  }

  // One part's proposal: the vertices of its move (all that may change, or
  // only the pieces near the log's entries from `from` on), their cut, and
  // which nodes change.
  template <class Classify>
  void Propose(Part& part, Classify& classify, std::size_t from) {
    BinaryMove& move = part.move;
    move.nodes.clear();
    move.label0.clear();
    move.label1.clear();
    part.changed.clear();
    part.new_labels.clear();
    const auto add = [&](int p) {
      int l0 = -1, l1 = -1;
      if (!classify(p, l0, l1)) return;
      vertex_of_[static_cast<std::size_t>(p)] = static_cast<int>(move.nodes.size());
      move.nodes.push_back(p);
      move.label0.push_back(l0);
      move.label1.push_back(l1);
    };
    if (from == kNever) {
      for (int p = move.begin; p < move.end; ++p) add(p);
    } else {
      const auto visit = [&](int q) {
        if (q >= move.begin && q < move.end && vertex_of_[static_cast<std::size_t>(q)] < 0) add(q);
      };
      for (std::size_t i = from; i < log_.size(); ++i) {
        const int c = log_[i];
        visit(c);
        for (int k = adj_.offsets[c]; k < adj_.offsets[c + 1]; ++k) visit(adj_.neighbours[k]);
      }
      // Whole pieces: every vertex joined to one found, through any edge.
      for (std::size_t v = 0; v < move.nodes.size(); ++v) {
        const int p = move.nodes[v];
        for (int k = adj_.offsets[p]; k < adj_.offsets[p + 1]; ++k) visit(adj_.neighbours[k]);
      }
    }
    if (move.nodes.empty()) return;
    const std::vector<char>& take = part.solver.Solve(problem_, adj_, labels_, move);
    for (std::size_t v = 0; v < move.nodes.size(); ++v) {
      const int target = take[v] ? move.label1[v] : move.label0[v];
      if (target != labels_[static_cast<std::size_t>(move.nodes[v])]) {
        part.changed.push_back(move.nodes[v]);
        part.new_labels.push_back(target);
      }
    }
    for (int p : move.nodes) vertex_of_[static_cast<std::size_t>(p)] = -1;
  }

  // Runs one move (an expansion to `alpha`, or a swap when it is -1) and
  // keeps it only when it lowers E.
  template <class Classify>
  bool Run(int alpha, double energy, double& delta, Classify classify) {
    const bool incremental = alpha >= 0 && masks_;
    const std::size_t log_before = log_.size();
    const auto from = [&](const Part& part) { return incremental ? part.log_mark[static_cast<std::size_t>(alpha)] : kNever; };
    if (parts_.size() == 1) {
      Propose(parts_[0], classify, from(parts_[0]));
    } else {
      tbb::parallel_for(std::size_t{0}, parts_.size(), [&](std::size_t i) { Propose(parts_[i], classify, from(parts_[i])); });
    }
    changed_.clear();
    new_labels_.clear();
    for (const Part& part : parts_) {
      changed_.insert(changed_.end(), part.changed.begin(), part.changed.end());
      new_labels_.insert(new_labels_.end(), part.new_labels.begin(), part.new_labels.end());
    }
    const double tolerance = -1e-9 * std::max(1.0, std::abs(energy));
    const Part* kept = nullptr;  // the one part kept alone, if any
    delta = changed_.empty() ? 0.0 : EnergyDelta(problem_, adj_, labels_, changed_, new_labels_, scratch_);
    if (!changed_.empty() && !(delta < tolerance) && parts_.size() > 1) {
      // The parts disagree across the seam: keep the better one alone.
      double best = 0;
      for (const Part& part : parts_) {
        if (part.changed.empty()) continue;
        const double d = EnergyDelta(problem_, adj_, labels_, part.changed, part.new_labels, scratch_);
        if (d < best) {
          best = d;
          kept = &part;
        }
      }
      if (kept != nullptr) {
        changed_ = kept->changed;
        new_labels_ = kept->new_labels;
        delta = best;
      }
    }
    const bool improved = !changed_.empty() && delta < tolerance;
    if (incremental) {
      // A part whose proposal was dropped must solve all of it again.
      for (Part& part : parts_) {
        const bool dropped = improved && kept != nullptr && kept != &part && !part.changed.empty();
        part.log_mark[static_cast<std::size_t>(alpha)] = dropped ? kNever : log_before;
      }
    }
    if (!improved) return false;
    for (std::size_t i = 0; i < changed_.size(); ++i) labels_[static_cast<std::size_t>(changed_[i])] = new_labels_[i];
    if (masks_) {
      for (int p : changed_) Refresh(p);
    }
    log_.insert(log_.end(), changed_.begin(), changed_.end());
    return true;
  }

  const LabelingProblem& problem_;
  const Adjacency adj_;
  std::vector<int>& labels_;
  const int n_, num_labels_;
  const float max_pair_;
  bool limited_ = false, masks_ = false;
  std::vector<std::uint32_t> allowed_;     // limited_: the labels each node may take (bit l)
  std::vector<std::uint32_t> expandable_;  // masks_: the labels each node may expand to
  std::vector<int> scratch_, vertex_of_, changed_, new_labels_;
  std::vector<int> log_;  // every node an accepted move changed, in order
  std::vector<Part> parts_;
};

}  // namespace

LabelingResult MinimizeLabeling(const LabelingProblem& problem, const LabelingOptions& options,
                                std::vector<int> initial) {
  const int n = problem.num_nodes();
  const int num_labels = problem.num_labels;
  LabelingResult result;
  if (initial.size() != static_cast<std::size_t>(n)) {
    initial.assign(static_cast<std::size_t>(n), 0);
    tbb::parallel_for(tbb::blocked_range<int>(0, n, 8192), [&](const tbb::blocked_range<int>& r) {
      for (int p = r.begin(); p != r.end(); ++p) {
        initial[static_cast<std::size_t>(p)] = BestLabel(&problem.unary[static_cast<std::size_t>(p) * num_labels], num_labels);
      }
    });
  }
  result.labels = std::move(initial);
  result.initial_energy = result.energy = LabelingEnergy(problem, result.labels);
  if (n == 0 || num_labels < 2) return result;
  MoveMaker maker(problem, options, result.labels);

  // A move repeated on an unchanged labelling finds nothing new (it is
  // optimal over all its choices), so each label (or pair) is skipped until
  // some other move has changed the labelling since it last ran.
  int moves = 0, last_improvement = -1;
  std::vector<int> last_run(static_cast<std::size_t>(num_labels) * num_labels, -1);
  const auto stale = [&](std::size_t key) { return last_run[key] >= 0 && last_improvement <= last_run[key]; };
  const auto record = [&](std::size_t key, bool improved_now, double delta) {
    last_run[key] = moves;
    if (improved_now) {
      last_improvement = moves;
      result.energy += delta;
    }
    ++moves;
    return improved_now;
  };
  for (int cycle = 0; cycle < options.max_cycles; ++cycle) {
    bool improved = false;
    double delta = 0;
    for (int alpha = 0; alpha < num_labels; ++alpha) {
      if (options.method == MoveMethod::kExpansion) {
        const auto key = static_cast<std::size_t>(alpha);
        if (!stale(key)) improved |= record(key, maker.Expand(alpha, result.energy, delta), delta);
        continue;
      }
      for (int beta = alpha + 1; beta < num_labels; ++beta) {
        const auto key = static_cast<std::size_t>(alpha) * num_labels + beta;
        if (!stale(key)) improved |= record(key, maker.Swap(alpha, beta, result.energy, delta), delta);
      }
    }
    ++result.cycles;
    result.cycle_energies.push_back(result.energy);
    if (!improved) break;
  }
  // The running sum drifts by rounding; report the exact value.
  result.energy = LabelingEnergy(problem, result.labels);
  return result;
}

}  // namespace percas::annotators
