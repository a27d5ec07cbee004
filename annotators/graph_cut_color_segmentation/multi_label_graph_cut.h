#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "percas/types/enum_names.h"

namespace percas::annotators {

// A multi-label energy over a graph (a Potts-like MRF with label-pair costs):
//
//   E(l) = Σ_p unary(p, l_p) + Σ_(p,q) weight_pq · pair_cost(l_p, l_q)
//
// pair_cost has a zero diagonal. Alpha-expansion needs it to be a metric;
// alpha-beta swap only needs it symmetric and non-negative.
struct LabelingProblem {
  struct Edge {
    int a;
    int b;
    float weight;  // >= 0
  };
  int num_labels = 0;
  std::vector<float> unary;      // node-major: unary[p · num_labels + l]
  std::vector<Edge> edges;       // each undirected edge once
  std::vector<float> pair_cost;  // num_labels × num_labels, row-major

  int num_nodes() const noexcept { return num_labels ? static_cast<int>(unary.size()) / num_labels : 0; }
  float Unary(int p, int l) const noexcept { return unary[static_cast<std::size_t>(p) * num_labels + l]; }
  float Pair(int a, int b) const noexcept { return pair_cost[static_cast<std::size_t>(a) * num_labels + b]; }
};

enum class MoveMethod { kExpansion, kSwap };
PERCAS_ENUM_NAMES(MoveMethod, "expansion", "swap")

struct LabelingOptions {
  MoveMethod method = MoveMethod::kExpansion;
  int max_cycles = 4;  // a cycle tries every label (or label pair) once
  // 0: every node may take every label. k > 0: a node may only take its k
  // labels of lowest unary cost (its starting label among them), an
  // approximation that keeps large graphs of ambiguous colours small.
  int candidate_labels = 0;

  template <class V>
  void Serialize(V& v) {
    v.Param("method", method, "move-making algorithm");
    v.Param("max_cycles", max_cycles, "move cycles at most (each tries every label)")
        .Range(1, 50);
    v.Param("candidate_labels", candidate_labels,
            "0: every point may take every label (exact moves); k: only its k best-fitting labels (faster on "
            "large regions of ambiguous colour, e.g. region: frame)")
        .Range(0, 32);
  }
};

struct LabelingResult {
  std::vector<int> labels;
  double initial_energy = 0;
  double energy = 0;
  // The energy after each cycle, for checking that moves never increase it.
  std::vector<double> cycle_energies;
  int cycles = 0;
};

// The first label of lowest cost, as std::min_element gives it, without
// its chain of dependent compares: the minimum is a vectorisable reduction.
inline int BestLabel(const float* cost, int num_labels) noexcept {
  float best_cost = cost[0];
  for (int l = 1; l < num_labels; ++l) best_cost = std::min(best_cost, cost[l]);
  int best = 0;
  while (best + 1 < num_labels && !(cost[best] <= best_cost)) ++best;
  return best;
}

// E(labels).
double LabelingEnergy(const LabelingProblem& problem, const std::vector<int>& labels);

// Minimises E by alpha-expansion or alpha-beta swap moves (Boykov, Veksler
// & Zabih 2001), each move an s-t minimum cut solved by OpenCV's GCGraph.
// Starts from `initial` or, when empty, from each node's best unary label.
// A node whose unary gap to the move's label exceeds everything its edges
// could ever save is left out of the cut (exact: it cannot change), and a
// move is kept only when it lowers the energy, so E never increases.
LabelingResult MinimizeLabeling(const LabelingProblem& problem, const LabelingOptions& options,
                                std::vector<int> initial = {});

}  // namespace percas::annotators
