#pragma once

#include <Eigen/Core>
#include <string>
#include <string_view>
#include <vector>

namespace percas::annotators {

// One colour label of the graph-cut segmentation: a Gaussian over
// (hue offset from the mean hue in degrees, saturation, value). The hue is
// compared as the shortest signed angle to the mean, so red at 355° and 5°
// are 10° apart, not 350°.
struct ColorLabelModel {
  std::string name;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();              // hue [0, 360), s, v in [0, 1]
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();    // degrees², 1, 1
};

// The labels and how cheaply one label may be swapped for another:
// swap_cost(a, b) in [0, 1] scales the evidence against giving a point
// label b when it fits a best, so labels that are easily confused (white and
// grey) are cheap to swap and a small grey patch in white is absorbed by
// smoothness, while red and blue are expensive and their boundary is kept.
struct ColorModel {
  std::string source = "default";  // the file it was read from
  std::vector<ColorLabelModel> labels;
  Eigen::MatrixXd swap_cost;       // labels × labels, symmetric, zero diagonal

  int size() const noexcept { return static_cast<int>(labels.size()); }
  // Index of the label of this name, or -1.
  int Find(std::string_view name) const noexcept;
};

// The vocabulary of ColorAnnotator (red … black) as Gaussians matching its
// hue sectors and saturation/value thresholds, with swap costs that make
// white/grey/black and hue neighbours cheap and everything else expensive.
ColorModel DefaultColorModel();

// Reads a colour-model file (docs/annotators.md, "Colour models"). Strict:
// unknown keys, a covariance that is not symmetric positive definite, a swap
// matrix that is not square or not symmetric, unknown label names are
// ConfigErrors that start with file:line:column.
ColorModel LoadColorModel(const std::string& path);
ColorModel ParseColorModel(std::string_view yaml_text, const std::string& display_name);

// The model as a file LoadColorModel reads back to the same model.
std::string ColorModelToYaml(const ColorModel& model);

// Fits one label to samples of (hue degrees, s, v): circular mean hue,
// covariance of the wrapped offsets, plus a small floor so that a label
// learned from uniform pixels stays positive definite.
ColorLabelModel FitColorLabel(std::string name, const std::vector<Eigen::Vector3f>& hsv_samples);

// Shortest signed angle from `to` to `from`, degrees in [-180, 180).
double HueOffset(double from, double to) noexcept;

}  // namespace percas::annotators
