#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <functional>
#include <map>
#include <numeric>
#include <random>

#include "graph_cut_color_segmentation/color_graph.h"
#include "graph_cut_color_segmentation/color_model.h"
#include "graph_cut_color_segmentation/color_split.h"
#include "graph_cut_color_segmentation/multi_label_graph_cut.h"
#include "percas/error.h"
#include "percas/io/pcd_io.h"
#include "percas/testing/annotator_runner.h"
#include "percas/typesystem/color_regions.h"
#include "percas/typesystem/color_segmentation.h"
#include "percas/synth/scene_generator.h"
#include "support/test_support.h"

namespace percas::annotators {
namespace {

using ::testing::HasSubstr;

// A flat organized cloud 1 m in front of the camera (2 mm pixels) whose
// colours come from `paint(u, v)`, with seeded per-channel noise.
PointCloud PaintedCloud(int w, int h, const std::function<Rgb(int, int)>& paint, double noise = 3.0,
                        std::uint32_t seed = 7) {
  PointCloud cloud(w, h);
  auto& colors = cloud.EnableColors();
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, noise);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const std::size_t i = static_cast<std::size_t>(v * w + u);
      cloud.positions()[i] = Eigen::Vector3f(0.002f * static_cast<float>(u), 0.002f * static_cast<float>(v), 1.f);
      const Rgb base = paint(u, v);
      for (int c = 0; c < 3; ++c) {
        colors[i][c] = static_cast<std::uint8_t>(std::clamp(base[c] + n(rng), 0.0, 255.0));
      }
    }
  }
  return cloud;
}

std::vector<int> AllPoints(const PointCloud& cloud) {
  std::vector<int> all(cloud.size());
  std::iota(all.begin(), all.end(), 0);
  return all;
}

struct Labelled {
  ColorGraph graph;
  LabelingResult result;
  int Count(const ColorModel& model, const std::string& name) const {
    return static_cast<int>(std::count(result.labels.begin(), result.labels.end(), model.Find(name)));
  }
};

Labelled Label(const PointCloud& cloud, const ColorModel& model, MoveMethod method = MoveMethod::kExpansion,
               ColorGraphOptions options = {}) {
  std::vector<int> node_of(cloud.size(), -1);
  Labelled out;
  out.graph = BuildColorGraph(cloud, AllPoints(cloud), model, options, node_of);
  out.result = MinimizeLabeling(out.graph.problem, {method, 10});
  return out;
}

// Three analytic regions: red left half, blue right half, a green square.
Rgb ThreeRegions(int u, int v) {
  if (u >= 20 && u < 40 && v >= 10 && v < 30) return {40, 165, 55};
  return u < 30 ? Rgb{200, 30, 30} : Rgb{30, 60, 205};
}

TEST(GraphCutColor, AnalyticRegionsGetExactPixelCountsDespiteNoise) {
  const ColorModel model = DefaultColorModel();
  const PointCloud cloud = PaintedCloud(60, 40, ThreeRegions, 12.0);
  const Labelled out = Label(cloud, model);
  EXPECT_EQ(out.Count(model, "green"), 400);
  EXPECT_EQ(out.Count(model, "red"), 30 * 40 - 200);
  EXPECT_EQ(out.Count(model, "blue"), 30 * 40 - 200);
  EXPECT_LE(out.result.energy, out.result.initial_energy);
}

TEST(GraphCutColor, EnergyNeverIncreasesAcrossMoves) {
  const ColorModel model = DefaultColorModel();
  // Heavy noise: the per-point best labels are speckled, the moves clean them.
  const PointCloud cloud = PaintedCloud(60, 40, ThreeRegions, 45.0, 11);
  for (MoveMethod method : {MoveMethod::kExpansion, MoveMethod::kSwap}) {
    const Labelled out = Label(cloud, model, method);
    double previous = out.result.initial_energy;
    ASSERT_FALSE(out.result.cycle_energies.empty());
    for (double e : out.result.cycle_energies) {
      EXPECT_LE(e, previous + 1e-6);
      previous = e;
    }
    EXPECT_LT(out.result.energy, 0.9 * out.result.initial_energy);  // the moves did something
    EXPECT_NEAR(out.result.energy, LabelingEnergy(out.graph.problem, out.result.labels), 1e-6 * out.result.energy);
  }
}

// ThreeRegions scaled by `s`.
std::function<Rgb(int, int)> ThreeRegionsScaled(int s) {
  return [s](int u, int v) { return ThreeRegions(u / s, v / s); };
}

TEST(GraphCutColor, AFrameLargeEnoughToSolveInTwoPartsGetsExactPixelCounts) {
  // 86 400 points are solved as an upper and a lower part at once; the green
  // square straddles where they meet.
  const ColorModel model = DefaultColorModel();
  const PointCloud cloud = PaintedCloud(360, 240, ThreeRegionsScaled(6), 8.0);
  const Labelled out = Label(cloud, model);
  EXPECT_EQ(out.Count(model, "green"), 400 * 36);
  EXPECT_EQ(out.Count(model, "red"), (30 * 40 - 200) * 36);
  EXPECT_EQ(out.Count(model, "blue"), (30 * 40 - 200) * 36);
}

TEST(MultiLabelGraphCut, ARestartFromTheResultFindsNoBetterMove) {
  // Later moves re-solve only the pieces near nodes that changed since their
  // label last ran; a fresh minimisation from the result re-solves every
  // piece, and must find nothing to improve. Both sizes: one part and two.
  const ColorModel model = DefaultColorModel();
  for (const int scale : {3, 6}) {
    const PointCloud cloud = PaintedCloud(60 * scale, 40 * scale, ThreeRegionsScaled(scale), 45.0, 11);
    const Labelled out = Label(cloud, model);
    ASSERT_GE(out.result.cycles, 2) << "scale " << scale;  // later cycles ran, from the log
    const LabelingResult again = MinimizeLabeling(out.graph.problem, {MoveMethod::kExpansion, 10}, out.result.labels);
    EXPECT_EQ(again.labels, out.result.labels) << "scale " << scale;
    EXPECT_NEAR(again.energy, out.result.energy, 1e-9 * out.result.energy) << "scale " << scale;
  }
}

TEST(GraphCutColor, ExpansionAndSwapAgreeOnEasyCases) {
  const ColorModel model = DefaultColorModel();
  const PointCloud cloud = PaintedCloud(60, 40, ThreeRegions, 8.0);
  EXPECT_EQ(Label(cloud, model, MoveMethod::kExpansion).result.labels,
            Label(cloud, model, MoveMethod::kSwap).result.labels);
}

// Brute force over every labelling of a small random problem.
double OptimalEnergy(const LabelingProblem& problem) {
  const int n = problem.num_nodes();
  std::vector<int> labels(static_cast<std::size_t>(n), 0);
  double best = std::numeric_limits<double>::max();
  for (;;) {
    best = std::min(best, LabelingEnergy(problem, labels));
    int k = 0;
    while (k < n && ++labels[k] == problem.num_labels) labels[k++] = 0;
    if (k == n) return best;
  }
}

LabelingProblem RandomProblem(int nodes, int labels, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.f, 4.f);
  LabelingProblem p;
  p.num_labels = labels;
  for (int i = 0; i < nodes * labels; ++i) p.unary.push_back(u(rng));
  for (int a = 0; a < nodes; ++a) {
    for (int b = a + 1; b < nodes; ++b) {
      if (u(rng) < 2.f) p.edges.push_back({a, b, u(rng)});
    }
  }
  p.pair_cost.assign(static_cast<std::size_t>(labels * labels), 1.f);
  for (int l = 0; l < labels; ++l) p.pair_cost[static_cast<std::size_t>(l * labels + l)] = 0.f;
  return p;
}

TEST(MultiLabelGraphCut, TwoLabelsReachTheGlobalOptimum) {
  for (std::uint32_t seed = 1; seed <= 20; ++seed) {
    const LabelingProblem p = RandomProblem(10, 2, seed);
    const LabelingResult r = MinimizeLabeling(p, {MoveMethod::kExpansion, 10});
    EXPECT_NEAR(r.energy, OptimalEnergy(p), 1e-4) << "seed " << seed;
  }
}

TEST(MultiLabelGraphCut, ManyLabelsStayWithinTheExpansionBoundAndAreLocallyOptimal) {
  for (std::uint32_t seed = 1; seed <= 10; ++seed) {
    const LabelingProblem p = RandomProblem(7, 3, seed);
    const double optimum = OptimalEnergy(p);
    for (MoveMethod method : {MoveMethod::kExpansion, MoveMethod::kSwap}) {
      LabelingResult r = MinimizeLabeling(p, {method, 20});
      // Potts: alpha-expansion is within a factor 2 of the optimum.
      EXPECT_LE(r.energy, 2.0 * optimum + 1e-6) << "seed " << seed;
      // No single node can lower the energy by changing its label.
      for (int node = 0; node < p.num_nodes(); ++node) {
        for (int l = 0; l < p.num_labels; ++l) {
          std::vector<int> changed = r.labels;
          changed[node] = l;
          EXPECT_GE(LabelingEnergy(p, changed), r.energy - 1e-5) << "seed " << seed << " node " << node;
        }
      }
    }
  }
}

// A patch inside a region, with a soft 6-pixel ramp at its border (shading).
std::function<Rgb(int, int)> PatchIn(Rgb outside, Rgb inside, int x0, int y0, int size) {
  return [=](int u, int v) {
    const int d = std::max({x0 - u, u - (x0 + size - 1), y0 - v, v - (y0 + size - 1), 0});
    const double t = d >= 6 ? 0.0 : 1.0 - d / 6.0;  // 1 inside, ramping to 0
    Rgb c;
    for (int k = 0; k < 3; ++k) c[k] = static_cast<std::uint8_t>(std::lround(t * inside[k] + (1 - t) * outside[k]));
    return c;
  };
}

TEST(GraphCutColor, SwapCostsAbsorbAWhiteGreyBoundaryAndKeepARedBlueOne) {
  const ColorModel model = DefaultColorModel();
  ColorModel no_swap_costs = model;
  no_swap_costs.swap_cost.setOnes();
  no_swap_costs.swap_cost.diagonal().setZero();

  // A grey-looking shaded patch on a white surface: white and grey are
  // cheap to swap, so smoothness absorbs the patch. (A smoothness at which
  // a 9-pixel patch is worth keeping only without the swap term.)
  ColorGraphOptions strong;
  strong.smoothness = 3.f;
  strong.neighborhood = 8;
  const PointCloud shaded = PaintedCloud(50, 50, PatchIn({215, 215, 215}, {135, 135, 135}, 20, 20, 9));
  const int grey_default = Label(shaded, model, MoveMethod::kExpansion, strong).Count(model, "grey");
  const int grey_uniform = Label(shaded, no_swap_costs, MoveMethod::kExpansion, strong).Count(no_swap_costs, "grey");
  EXPECT_EQ(grey_default, 0);
  EXPECT_GE(grey_uniform, 81);  // without the swap term the patch stays grey

  // The same patch in blue on red: red and blue are expensive to swap.
  const PointCloud printed = PaintedCloud(50, 50, PatchIn({200, 30, 30}, {30, 60, 205}, 20, 20, 9));
  EXPECT_GE(Label(printed, model, MoveMethod::kExpansion, strong).Count(model, "blue"), 81);
  EXPECT_GE(Label(printed, no_swap_costs, MoveMethod::kExpansion, strong).Count(no_swap_costs, "blue"), 81);
}

TEST(GraphCutColor, UnorganizedCloudsUseNearestNeighbours) {
  const ColorModel model = DefaultColorModel();
  const PointCloud grid = PaintedCloud(60, 40, ThreeRegions, 12.0);
  PointCloud flat(static_cast<int>(grid.size()), 1);
  flat.positions() = grid.positions();
  flat.EnableColors() = grid.colors();
  const Labelled out = Label(flat, model);
  EXPECT_FALSE(out.graph.problem.edges.empty());
  EXPECT_EQ(out.Count(model, "green"), 400);
  EXPECT_EQ(out.Count(model, "red"), 1000);
}

// --- colour models ----------------------------------------------------------

TEST(ColorModel, DefaultsFollowTheColorAnnotatorVocabulary) {
  const ColorModel model = DefaultColorModel();
  ASSERT_EQ(model.size(), 11);
  EXPECT_EQ(model.labels.front().name, "red");
  EXPECT_EQ(model.labels.back().name, "black");
  EXPECT_TRUE(model.swap_cost.isApprox(model.swap_cost.transpose()));
  EXPECT_DOUBLE_EQ(model.swap_cost(model.Find("white"), model.Find("grey")), 0.3);
  EXPECT_DOUBLE_EQ(model.swap_cost(model.Find("red"), model.Find("blue")), 1.0);
  // Prototype colours of the vocabulary fit their own label best.
  const ColorDataTerm data(model);
  const std::vector<std::pair<std::string, Eigen::Vector3f>> prototypes = {
      {"red", {358, 0.85f, 0.78f}}, {"yellow", {55, 0.82f, 0.88f}}, {"blue", {228, 0.85f, 0.8f}},
      {"white", {30, 0.02f, 0.92f}}, {"grey", {200, 0.03f, 0.5f}},  {"black", {10, 0.4f, 0.08f}}};
  for (const auto& [name, hsv] : prototypes) {
    std::vector<float> cost(11);
    data.Costs(hsv[0], hsv[1], hsv[2], cost.data());
    EXPECT_EQ(model.labels[std::min_element(cost.begin(), cost.end()) - cost.begin()].name, name);
  }
}

TEST(ColorModel, FileExtendsTheDefaultsAndRoundTrips) {
  const ColorModel model = ParseColorModel(R"(
labels:
  - name: metal
    mean: [210, 0.08, 0.6]
    stddev: [60, 0.06, 0.15]
  - name: red
    mean: [355, 0.8, 0.7]
    stddev: [6, 0.2, 0.2]
swap_costs:
  - between: [metal, grey]
    cost: 0.2
)",
                                           "model.yaml");
  ASSERT_EQ(model.size(), 12);
  EXPECT_EQ(model.labels[11].name, "metal");
  EXPECT_DOUBLE_EQ(model.labels[0].mean[0], 355);
  EXPECT_DOUBLE_EQ(model.swap_cost(11, model.Find("grey")), 0.2);
  EXPECT_DOUBLE_EQ(model.swap_cost(model.Find("grey"), 11), 0.2);
  EXPECT_DOUBLE_EQ(model.swap_cost(11, 0), 1.0);
  const ColorModel again = ParseColorModel(ColorModelToYaml(model), "again.yaml");
  ASSERT_EQ(again.size(), model.size());
  for (int l = 0; l < model.size(); ++l) {
    EXPECT_EQ(again.labels[l].name, model.labels[l].name);
    EXPECT_TRUE(again.labels[l].covariance.isApprox(model.labels[l].covariance));
    EXPECT_TRUE(again.labels[l].mean.isApprox(model.labels[l].mean));
  }
  EXPECT_TRUE(again.swap_cost.isApprox(model.swap_cost));
}

void ExpectModelError(const std::string& yaml, const std::string& where, const std::string& what) {
  try {
    ParseColorModel(yaml, "bad.yaml");
    ADD_FAILURE() << "accepted: " << yaml;
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr(where));
    EXPECT_THAT(e.what(), HasSubstr(what));
  }
}

TEST(ColorModel, BadFilesNameFileLineAndProblem) {
  ExpectModelError("labels:\n  - name: a\n    mean: [10, 0.5, 0.5]\n    covariance: [[1, 0, 0], [0, -1, 0], [0, 0, 1]]\n",
                   "bad.yaml:4:17: labels[0].covariance", "not positive definite");
  ExpectModelError("labels:\n  - name: a\n    mean: [10, 0.5, 0.5]\n    covariance: [[1, 2, 0], [0, 1, 0], [0, 0, 1]]\n",
                   "bad.yaml:4:17", "not symmetric");
  ExpectModelError("swap_costs:\n  - between: [white, silver]\n    cost: 0.1\n", "bad.yaml:2:22: swap_costs[0].between",
                   "unknown label 'silver' (known: red, orange");
  ExpectModelError("base: none\nlabels:\n  - {name: a, mean: [0, 0.5, 0.5], stddev: [5, 0.1, 0.1]}\n"
                   "  - {name: b, mean: [90, 0.5, 0.5], stddev: [5, 0.1, 0.1]}\nswap_matrix:\n  - [0, 1]\n  - [1, 0, 1]\n",
                   "bad.yaml:7:5: swap_matrix[1]", "not square");
  ExpectModelError("base: none\nlabels:\n  - {name: a, mean: [0, 0.5, 0.5], stddev: [5, 0.1, 0.1]}\nswap_matrix:\n  - [0]\n  - [1]\n",
                   "bad.yaml:5:3: swap_matrix", "square matrix of 1 rows");
  ExpectModelError("labels:\n  - name: a\n    mean: [10, 0.5, 0.5]\n    sd: [1, 1, 1]\n", "bad.yaml:4:5: labels[0].sd",
                   "unknown key 'sd'");
  ExpectModelError("labels:\n  - {name: a, [mean]: [1, 1, 1]}\n", "bad.yaml:2:15", "a key must be a name");
  ExpectModelError("labels:\n  - name: a\n    mean: [400, 0.5, 0.5]\n    stddev: [1, 1, 1]\n", "bad.yaml:3:11",
                   "hue in [0, 360)");
}

TEST(ColorModel, FittedLabelsHandleHueWrapAround) {
  std::vector<Eigen::Vector3f> reds;
  for (int i = 0; i < 100; ++i) reds.emplace_back(i % 2 ? 356.f : 4.f, 0.8f, 0.7f);  // ±4° around 0
  const ColorLabelModel red = FitColorLabel("red", reds);
  EXPECT_NEAR(HueOffset(red.mean[0], 0.0), 0.0, 1e-6);
  EXPECT_NEAR(red.covariance(0, 0), 16.0 + 1.0, 1e-6);  // spread of ±4°, plus the floor
  EXPECT_NEAR(red.mean[1], 0.8, 1e-6);
  EXPECT_DOUBLE_EQ(HueOffset(5, 355), 10);
  EXPECT_DOUBLE_EQ(HueOffset(355, 5), -10);
}

// --- splitting by colour -----------------------------------------------------

std::vector<std::vector<int>> Split(const PointCloud& cloud) {
  const ColorModel model = DefaultColorModel();
  const Labelled out = Label(cloud, model);
  return SplitByColor(cloud, AllPoints(cloud), out.graph, out.result.labels, ColorSplitOptions{});
}

TEST(ColorSplit, TwoColoursSideBySideBecomeTwoParts) {
  // 120 × 60 pixels at 2 mm: two 12 cm × 12 cm faces, red and blue.
  const auto parts = Split(PaintedCloud(120, 60, [](int u, int) { return u < 60 ? Rgb{200, 30, 30} : Rgb{30, 60, 205}; }));
  ASSERT_EQ(parts.size(), 2u);
  EXPECT_EQ(parts[0].size(), 3600u);
  EXPECT_EQ(parts[1].size(), 3600u);
}

TEST(ColorSplit, PrintedLabelsAndStripesDoNotSplit) {
  // A white label printed in the middle of a red face.
  EXPECT_EQ(Split(PaintedCloud(120, 60, [](int u, int v) {
              return (u > 30 && u < 90 && v > 15 && v < 45) ? Rgb{235, 235, 235} : Rgb{200, 30, 30};
            })).size(),
            1u);
  // A 1.2 cm blue band across the whole face: narrow, and it separates two red halves.
  EXPECT_EQ(Split(PaintedCloud(120, 60, [](int u, int) { return (u >= 54 && u < 60) ? Rgb{30, 60, 205} : Rgb{200, 30, 30}; }))
                .size(),
            1u);
  // A small patch in a corner: under min_part_ratio.
  EXPECT_EQ(Split(PaintedCloud(120, 60, [](int u, int v) { return (u < 20 && v < 20) ? Rgb{30, 60, 205} : Rgb{200, 30, 30}; }))
                .size(),
            1u);
}

// --- the annotator ------------------------------------------------------------

TEST(GraphCutColorSegmentation, TouchingObjectsOfDifferentColoursComeApartAndPrintedOnesStayWhole) {
  testing::AnnotatorRunner normals("NormalEstimator");
  testing::AnnotatorRunner planes("PlaneAnnotator", "{min_inliers: 2000}");
  testing::AnnotatorRunner clusters("ClusterExtractor");
  testing::AnnotatorRunner colour("GraphCutColorSegmentation", "{split: true}");
  synth::ClutterSceneOptions options;
  options.printed_share = 0.5;
  int pairs = 0, split_before = 0, split_after = 0, printed = 0, printed_whole = 0;
  for (std::uint64_t seed = 600; seed < 610; ++seed) {
    const synth::RenderedFrame frame = synth::Render(synth::RandomClutterScene(seed, options));
    Cas cas = test::MakeCas(frame.cloud);
    cas.camera_to_world() = frame.spec.camera_to_world;
    for (auto* step : {&normals, &planes, &clusters}) ASSERT_TRUE(step->Process(cas).ok());
    const std::vector<double> before = synth::BestHypothesisIou(cas, frame);
    ASSERT_TRUE(colour.Process(cas).ok());
    const std::vector<double> after = synth::BestHypothesisIou(cas, frame);
    for (std::size_t k = 0; k + 1 < frame.objects.size(); k += 2) {  // objects come in pairs
      if (frame.objects[k].visible_points < 300 || frame.objects[k + 1].visible_points < 300) continue;
      ++pairs;
      split_before += before[k] >= 0.5 && before[k + 1] >= 0.5;
      split_after += after[k] >= 0.5 && after[k + 1] >= 0.5;
    }
    for (const auto& o : frame.objects) {
      if (!o.spec.band_color || o.visible_points < 300) continue;
      ++printed;
      // None when it merged with its partner: not a split.
      printed_whole += synth::HypothesesMostlyOn(cas, frame, o.label) <= 1;
    }
  }
  ASSERT_GE(pairs, 12);
  ASSERT_GE(printed, 4);
  EXPECT_GE(split_after, split_before + 2) << "colour should split pairs that geometry left merged";
  EXPECT_GE(static_cast<double>(split_after) / pairs, 0.85) << split_after << " of " << pairs;
  // A band on a can seen at a grazing angle can still look like a step.
  EXPECT_GE(static_cast<double>(printed_whole) / printed, 0.85) << printed_whole << " of " << printed << " printed objects whole";
}

// Real Kinect frames of mOSD through normals, planes, clusters and the
// split: the best IoU of each labelled part with a hypothesis.
std::map<std::uint32_t, double> RealPartIous(const std::string& path, const std::string& colour_params) {
  testing::AnnotatorRunner normals("NormalEstimator");
  testing::AnnotatorRunner planes("PlaneAnnotator", "{min_inliers: 2000}");
  testing::AnnotatorRunner clusters("ClusterExtractor");
  testing::AnnotatorRunner colour("GraphCutColorSegmentation", colour_params);
  PointCloud cloud = ReadPcd(path);
  const std::vector<std::uint32_t> truth = cloud.labels();
  Cas cas = test::MakeCas(std::move(cloud));
  for (auto* step : {&normals, &planes, &clusters, &colour}) EXPECT_TRUE(step->Process(cas).ok());
  std::map<std::uint32_t, std::int64_t> size;
  for (std::uint32_t l : truth) size[l] += l >= 20;
  std::map<std::uint32_t, double> best;
  for (const auto& h : cas.hypotheses()) {
    std::map<std::uint32_t, std::int64_t> shared;
    for (int i : h.indices()) ++shared[truth[static_cast<std::size_t>(i)]];
    for (const auto& [label, n] : shared) {
      if (label < 20) continue;
      const double iou = static_cast<double>(n) / static_cast<double>(size[label] + static_cast<std::int64_t>(h.indices().size()) - n);
      best[label] = std::max(best[label], iou);
    }
  }
  return best;
}

// A white box on a blue one (mOSD learn22), fronts nearly flush: the
// boundary folds along the boxes' sides only, 3 of its 11 stretches. Each
// box is a hypothesis of its own; without the split they are one.
TEST(GraphCutColorSegmentation, RealStackedBoxesWithNearlyFlushFrontsComeApart) {
  PERCAS_REQUIRE_SHARED(path, "real/mosd-learn/learn22.pcd");
  const auto without = RealPartIous(path, "{split: false}");
  ASSERT_LT(std::min(without.at(20), without.at(30)), 0.5) << "geometry alone already splits them";
  const auto with = RealPartIous(path, "{split: true}");
  EXPECT_GE(with.at(20), 0.7);
  EXPECT_GE(with.at(30), 0.7);
}

// A bowl (mOSD learn33) whose colour boundary shows one concave stretch
// of three: print and shading, not a second object. The bowl stays whole.
TEST(GraphCutColorSegmentation, OneNoisyStretchOfAShortBoundaryDoesNotSplitARealObject) {
  PERCAS_REQUIRE_SHARED(path, "real/mosd-learn/learn33.pcd");
  const auto without = RealPartIous(path, "{split: false}");
  const auto with = RealPartIous(path, "{split: true}");
  ASSERT_GE(without.at(40), 0.8);
  EXPECT_NEAR(with.at(40), without.at(40), 0.01);
}

TEST(GraphCutColorSegmentation, WritesTheViewRegionsAndLegend) {
  Cas cas = test::MakeCas(PaintedCloud(60, 40, ThreeRegions, 8.0));
  std::vector<int> left;
  for (int i = 0; i < 60 * 40; ++i) {
    if (i % 60 < 30) left.push_back(i);
  }
  cas.AddHypothesis(left, Roi{0, 0, 30, 40});
  testing::AnnotatorRunner runner("GraphCutColorSegmentation");
  ASSERT_TRUE(runner.Process(cas).ok());
  ASSERT_TRUE(cas.HasView(View::kColorLabels));
  const auto* regions = cas.hypotheses()[0].Find<ColorRegions>();
  ASSERT_NE(regions, nullptr);
  ASSERT_EQ(regions->labels.size(), 2u);
  EXPECT_EQ(regions->labels[0], "red");
  EXPECT_EQ(regions->point_counts[0], 1000);
  EXPECT_EQ(regions->labels[1], "green");
  EXPECT_EQ(regions->point_counts[1], 200);
  EXPECT_NEAR(regions->ratios[1], 200.0 / 1200.0, 1e-6);
  EXPECT_NEAR(regions->mean_hsv[0][1], 170.0 / 200.0, 0.03);  // saturation of (200, 30, 30)
  const auto legend = cas.Select<ColorSegmentation>();
  ASSERT_EQ(legend.size(), 1u);
  EXPECT_EQ(legend[0]->labels.size(), 11u);
  EXPECT_EQ(legend[0]->labelled_points, 1200);
  const auto& view = *cas.cloud()->FindAttribute(kColorLabelAttribute);
  EXPECT_EQ(legend[0]->labels[static_cast<std::size_t>(view[0])], "red");
  EXPECT_TRUE(std::isnan(view[59]));  // outside every hypothesis
}

TEST(GraphCutColorSegmentation, BadModelFileIsAnOpenError) {
  const std::string path = test::TempDir("graph_cut_model") + "/model.yaml";
  test::WriteTextFile(path, "swap_costs:\n  - between: [white, silver]\n    cost: 0.1\n");
  testing::AnnotatorRunner runner("GraphCutColorSegmentation", "{model: '" + path + "'}");
  Cas cas = test::MakeCas(PaintedCloud(10, 10, ThreeRegions));
  const Status status = runner.Process(cas);
  EXPECT_FALSE(status.ok());
  EXPECT_THAT(status.message(), HasSubstr(path + ":2:22"));
  EXPECT_THAT(status.message(), HasSubstr("unknown label 'silver'"));
}

}  // namespace
}  // namespace percas::annotators
