#include <tbb/parallel_for.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "common/cluster_roi.h"
#include "color_graph.h"
#include "color_model.h"
#include "color_annotator/color_naming.h"
#include "color_split.h"
#include "multi_label_graph_cut.h"
#include "percas/annotator/annotator_spec.h"
#include "percas/error.h"
#include "percas/cas/roi.h"
#include "percas/plugin.h"
#include "percas/typesystem/color_regions.h"
#include "percas/typesystem/color_segmentation.h"

namespace percas::annotators {
namespace {

ColorRegions RegionsOf(const PointCloud& cloud, const std::vector<int>& indices, const std::vector<float>& view,
                       const ColorModel& model) {
  const int num_labels = model.size();
  std::vector<std::int64_t> counts(static_cast<std::size_t>(num_labels), 0);
  std::vector<Eigen::Vector4d> sums(static_cast<std::size_t>(num_labels), Eigen::Vector4d::Zero());  // cos·s, sin·s, s, v
  std::int64_t total = 0;
  for (int i : indices) {
    const float l = view[static_cast<std::size_t>(i)];
    if (!std::isfinite(l)) continue;
    const auto label = static_cast<std::size_t>(l);
    const Hsv c = ToHsv(cloud.colors()[static_cast<std::size_t>(i)]);
    const double rad = c.h * std::numbers::pi / 180.0;
    sums[label] += Eigen::Vector4d(c.s * std::cos(rad), c.s * std::sin(rad), c.s, c.v);
    ++counts[label];
    ++total;
  }
  std::vector<int> order;
  for (int l = 0; l < num_labels; ++l) {
    if (counts[static_cast<std::size_t>(l)] > 0) order.push_back(l);
  }
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return counts[a] > counts[b]; });
  ColorRegions regions;
  for (int l : order) {
    const auto& s = sums[static_cast<std::size_t>(l)];
    const double n = static_cast<double>(counts[static_cast<std::size_t>(l)]);
    double hue = std::atan2(s[1], s[0]) * 180.0 / std::numbers::pi;
    if (hue < 0) hue += 360.0;
    regions.labels.push_back(model.labels[static_cast<std::size_t>(l)].name);
    regions.point_counts.push_back(counts[static_cast<std::size_t>(l)]);
    regions.ratios.push_back(static_cast<float>(n / static_cast<double>(total)));
    regions.mean_hsv.emplace_back(static_cast<float>(hue), static_cast<float>(s[2] / n), static_cast<float>(s[3] / n));
  }
  return regions;
}

}  // namespace

// Which points one labelling problem holds.
enum class LabelRegion { kHypotheses, kFrame };
PERCAS_ENUM_NAMES(LabelRegion, "hypotheses", "frame")

class GraphCutColorSegmentation final : public Annotator {
 public:
  static void Declare(AnnotatorSpec<GraphCutColorSegmentation>& spec) {
    spec.Doc("Per-point colour labels by multi-label graph cut (alpha-expansion or alpha-beta swap): HSV Gaussians "
             "per label, contrast- and depth-sensitive smoothness, label-swap costs. Writes the color_labels view, "
             "each hypothesis' colour regions (percas.ColorRegions) and, with split, splits hypotheses into "
             "colour-consistent connected parts (touching objects of different colours).");
    spec.Reads(View::kCloud)
        .Reads(View::kHypotheses)
        .Writes(View::kColorLabels)
        .Writes(View::kHypotheses)
        .Writes<ColorRegions>()
        .Writes<ColorSegmentation>();
    spec.Param("model", &GraphCutColorSegmentation::model_path_,
               "colour model YAML (labels and swap costs); empty: ColorAnnotator's vocabulary "
               "(relative paths are taken from the working directory)");
    spec.Param("region", &GraphCutColorSegmentation::region_,
               "label each hypothesis' points (one graph per hypothesis) or every valid point of the frame");
    spec.Options(&GraphCutColorSegmentation::graph_options_).Options(&GraphCutColorSegmentation::labeling_options_);
    spec.Param("split", &GraphCutColorSegmentation::split_,
               "split hypotheses into colour-consistent connected parts (not yet annotated hypotheses only)");
    spec.Options(&GraphCutColorSegmentation::split_options_);
  }

  Status Open() override {
    try {
      model_ = model_path_.empty() ? DefaultColorModel() : LoadColorModel(model_path_);
    } catch (const ConfigError& e) {
      return Status::Error(std::string("parameter model: ") + e.what());
    }
    if (model_.size() < 2) return Status::Error("the colour model " + model_.source + " needs at least two labels");
    return Status::Ok();
  }

  Status Process(Cas& cas) override {
    PointCloud& cloud = cas.RequireCloud();
    if (!cloud.has_colors()) return Status::Error("the cloud has no colours");
    std::vector<float>& view = cloud.Attribute(kColorLabelAttribute);
    std::fill(view.begin(), view.end(), std::numeric_limits<float>::quiet_NaN());

    // One labelling problem per hypothesis (solved in parallel), or one for the frame.
    std::vector<std::vector<int>> regions;
    if (region_ == LabelRegion::kFrame) {
      std::vector<int> all;
      for (std::size_t i = 0; i < cloud.size(); ++i) all.push_back(static_cast<int>(i));
      regions.push_back(std::move(all));
    } else {
      for (const auto& h : cas.hypotheses()) regions.push_back(h.indices());
    }
    std::vector<Solved> solved(regions.size());
    const bool parallel = regions.size() > 1 && cloud.organized();
    auto solve = [&](std::size_t r, std::vector<int>& node_of) {
      solved[r].graph = BuildColorGraph(cloud, regions[r], model_, graph_options_, node_of);
      solved[r].result = MinimizeLabeling(solved[r].graph.problem, labeling_options_);
    };
    if (parallel) {
      tbb::parallel_for(std::size_t{0}, regions.size(), [&](std::size_t r) {
        thread_local std::vector<int> node_of;
        node_of.assign(cloud.size(), -1);
        solve(r, node_of);
      });
    } else {
      std::vector<int> node_of(cloud.size(), -1);
      for (std::size_t r = 0; r < regions.size(); ++r) solve(r, node_of);
    }

    ColorSegmentation summary;
    for (const auto& l : model_.labels) summary.labels.push_back(l.name);
    summary.model = model_path_.empty() ? "default" : model_path_;
    summary.method = std::string(EnumName(labeling_options_.method));
    for (const auto& s : solved) {
      for (std::size_t k = 0; k < s.graph.points.size(); ++k) {
        view[static_cast<std::size_t>(s.graph.points[k])] = static_cast<float>(s.result.labels[k]);
      }
      summary.energy += s.result.energy;
      summary.initial_energy += s.result.initial_energy;
      summary.cycles = std::max<std::int64_t>(summary.cycles, s.result.cycles);
      summary.labelled_points += static_cast<std::int64_t>(s.graph.points.size());
    }

    if (split_) SplitHypotheses(cas, cloud, solved);
    for (auto& h : cas.hypotheses()) {
      ColorRegions colour = RegionsOf(cloud, h.indices(), view, model_);
      if (colour.labels.empty()) continue;
      const float confidence = colour.ratios.front();
      cas.Annotate(h, std::move(colour), confidence);
    }
    cas.Annotate(std::move(summary));
    return Status::Ok();
  }

 private:
  // One labelling problem and its solution: one per hypothesis, or one for the frame.
  struct Solved {
    ColorGraph graph;
    LabelingResult result;
  };

  void SplitHypotheses(Cas& cas, const PointCloud& cloud, const std::vector<Solved>& solved) {
    const bool one_graph_per_hypothesis = region_ == LabelRegion::kHypotheses;
    const std::size_t count = cas.hypotheses().size();  // parts added below are not split again
    std::vector<int> node_of;
    for (std::size_t h = 0; h < count; ++h) {
      Hypothesis& hypothesis = cas.hypotheses()[h];
      if (!hypothesis.annotations().empty()) continue;  // what earlier steps found would no longer match
      ColorGraph own;
      const ColorGraph* graph = nullptr;
      std::vector<int> labels;
      if (one_graph_per_hypothesis) {
        graph = &solved[h].graph;
        labels = solved[h].result.labels;
      } else {
        // Frame-wide labelling: this hypothesis' subgraph, labels from the view.
        if (node_of.empty()) node_of.assign(cloud.size(), -1);
        own = BuildColorGraph(cloud, hypothesis.indices(), model_, graph_options_, node_of);
        const auto& view = *cloud.FindAttribute(kColorLabelAttribute);
        for (int i : own.points) labels.push_back(static_cast<int>(view[static_cast<std::size_t>(i)]));
        graph = &own;
      }
      auto parts = SplitByColor(cloud, hypothesis.indices(), *graph, labels, split_options_);
      if (parts.size() < 2) continue;
      for (std::size_t p = 1; p < parts.size(); ++p) {
        const Roi roi = cloud.organized() ? RoiOf(parts[p], cloud.width()) : Roi{};
        cas.AddHypothesis(std::move(parts[p]), roi);
      }
      Hypothesis& kept = cas.hypotheses()[h];
      if (cloud.organized()) kept.set_roi(RoiOf(parts[0], cloud.width()));
      kept.mutable_indices() = std::move(parts[0]);
    }
  }

  std::string model_path_;
  LabelRegion region_ = LabelRegion::kHypotheses;
  bool split_ = false;

  ColorModel model_;
  ColorGraphOptions graph_options_;
  LabelingOptions labeling_options_;
  ColorSplitOptions split_options_;
};

PERCAS_REGISTER_ANNOTATOR(GraphCutColorSegmentation, "GraphCutColorSegmentation");

}  // namespace percas::annotators
