#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "color_model.h"
#include "multi_label_graph_cut.h"
#include "percas/cas/point_cloud.h"

namespace percas::annotators {

struct ColorGraphOptions {
  // λ: the cost of a label change between two neighbours of equal colour
  // and depth, in units of the data term (negative log-likelihood).
  float smoothness = 1.5f;
  int neighborhood = 4;        // organized clouds: 4 or 8 pixel neighbours
  int k_neighbors = 8;         // unorganized clouds: nearest neighbours
  // RGB distance (0-255 per channel, over the three) at which neighbours
  // keep e^-1/2 of the smoothness: label changes are cheap across colour
  // edges and expensive inside gradual shading.
  float contrast_sigma = 30.f;
  float depth_sigma = 0.01f;   // metres: neighbours this far apart keep e^-1 of the smoothness
  float max_data_cost = 30.f;  // data terms are capped so one odd pixel cannot dominate

  template <class V>
  void Serialize(V& v) {
    v.Param("smoothness", smoothness,
            "cost of a label change between equal-coloured neighbours, in data-term units")
        .Range(0.0, 100.0);
    v.Param("neighborhood", neighborhood, "pixel neighbours in organized clouds: 4 or 8")
        .Range(4, 8);
    v.Param("k_neighbors", k_neighbors, "nearest neighbours in unorganized clouds")
        .Range(2, 32);
    v.Param("contrast_sigma", contrast_sigma,
            "RGB distance (0-255 per channel) at which neighbours keep e^-1/2 of the smoothness")
        .Range(1.0, 500.0);
    v.Param("depth_sigma", depth_sigma,
            "neighbours this far apart keep e^-1 of the smoothness, metres")
        .Range(0.0005, 0.5);
    v.Param("max_data_cost", max_data_cost,
            "cap of a point's data term (negative log-likelihood above its best label)")
        .Range(1.0, 1000.0);
  }
  void Validate() const {
    if (neighborhood != 4 && neighborhood != 8) {
      throw std::invalid_argument("neighborhood: expected 4 or 8, got " + std::to_string(neighborhood));
    }
  }
};

// The colour labelling problem over some points of a cloud: one node per
// point with a finite position. Data term of label l at a point whose
// best-fitting label is b: swap_cost(b, l) · (NLL(l) − NLL(b)), capped, with
// NLL the label Gaussian's negative log-likelihood of the point's HSV, so
// giving a point a label easily confused with its own (white for grey) is
// cheap and an unlikely one (blue for red) costs the full evidence. Potts
// smoothness between neighbours, weighted λ·exp(-|Δrgb|²/2σc²)·exp(-(|Δp|/σ)²).
// (A fixed σc, not GrabCut's β from the mean contrast: on clean objects the
// mean is sensor noise, and any shading gradient would become a free cut.)
struct ColorGraph {
  std::vector<int> points;  // node → cloud index
  LabelingProblem problem;
  // Every neighbour pair within 3 σ in space, whatever their colours: the
  // connectivity that splitting by colour follows (problem.edges leaves
  // out pairs across strong colour edges, whose weight is negligible).
  std::vector<std::pair<int, int>> neighbours;
};

// `indices` are cloud points (all valid points of the frame, or one
// hypothesis); the cloud needs colours. `node_of` is scratch of cloud size,
// all -1, and is left that way.
ColorGraph BuildColorGraph(const PointCloud& cloud, const std::vector<int>& indices, const ColorModel& model,
                           const ColorGraphOptions& options, std::vector<int>& node_of);

// Data terms (negative log-likelihood) of one HSV colour under every label.
class ColorDataTerm {
 public:
  explicit ColorDataTerm(const ColorModel& model);
  // cost[l] for l in labels; hue degrees, s and v in [0, 1].
  void Costs(float hue, float sat, float val, float* cost) const noexcept;
  int num_labels() const noexcept { return static_cast<int>(mean_h_.size()); }

 private:
  // Per label: the mean, the symmetric inverse covariance (off-diagonal
  // entries doubled) and ½ log det Σ.
  std::vector<float> mean_h_, mean_s_, mean_v_;
  std::vector<float> inv_hh_, inv_hs_, inv_hv_, inv_ss_, inv_sv_, inv_vv_;
  std::vector<float> log_norm_;
};

}  // namespace percas::annotators
