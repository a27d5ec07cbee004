#include "color_model.h"

#include <yaml-cpp/yaml.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <numbers>
#include <set>
#include <sstream>

#include "percas/error.h"

namespace percas::annotators {
namespace {

struct DefaultLabel {
  const char* name;
  double hue, hue_sd, sat, sat_sd, val, val_sd;
};

// Means and spreads follow ColorAnnotator's sectors (docs/annotators.md):
// each hue sector's centre, about a third of its width as one standard
// deviation; achromatic labels have a hue spread so wide it barely counts.
constexpr DefaultLabel kDefaults[] = {
    {"red", 0, 9, 0.7, 0.25, 0.65, 0.25},     {"orange", 27, 8, 0.75, 0.22, 0.75, 0.22},
    {"yellow", 55, 9, 0.7, 0.22, 0.75, 0.22}, {"green", 117, 24, 0.6, 0.25, 0.6, 0.25},
    {"cyan", 180, 9, 0.6, 0.25, 0.7, 0.25},   {"blue", 225, 17, 0.65, 0.25, 0.6, 0.25},
    {"purple", 272, 11, 0.55, 0.25, 0.55, 0.25}, {"pink", 317, 16, 0.5, 0.25, 0.75, 0.22},
    {"white", 0, 400, 0.05, 0.07, 0.85, 0.12},  {"grey", 0, 400, 0.06, 0.07, 0.45, 0.13},
    {"black", 0, 400, 0.3, 0.35, 0.1, 0.08},
};

// Hue neighbours and the achromatic ladder are likely confusions; every
// other pair costs 1.
struct DefaultSwap {
  const char* a;
  const char* b;
  double cost;
};
constexpr DefaultSwap kDefaultSwaps[] = {
    {"white", "grey", 0.3},   {"grey", "black", 0.4},  {"white", "black", 0.7},   {"red", "orange", 0.5},
    {"orange", "yellow", 0.5}, {"yellow", "green", 0.5}, {"green", "cyan", 0.5},   {"cyan", "blue", 0.5},
    {"blue", "purple", 0.5},  {"purple", "pink", 0.5},  {"pink", "red", 0.5},
};

struct Context {
  std::string file;
  std::string key;
  Context Child(const std::string& k) const { return {file, key.empty() ? k : key + "." + k}; }
  Context Index(std::size_t i) const { return {file, key + "[" + std::to_string(i) + "]"}; }
  [[noreturn]] void Fail(const YAML::Node& node, const std::string& message) const {
    std::string where = file;
    if (node.IsDefined() && !node.Mark().is_null()) {
      where += ":" + std::to_string(node.Mark().line + 1) + ":" + std::to_string(node.Mark().column + 1);
    }
    throw ConfigError(where + ": " + (key.empty() ? "" : key + ": ") + message);
  }
};

void CheckKeys(const YAML::Node& map, const Context& ctx, const std::set<std::string>& allowed) {
  if (!map.IsMap()) ctx.Fail(map, "expected a mapping");
  for (const auto& kv : map) {
    if (!kv.first.IsScalar()) ctx.Fail(kv.first, "a key must be a name");
    const auto key = kv.first.as<std::string>();
    if (allowed.count(key)) continue;
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
    ctx.Child(key).Fail(kv.first, "unknown key '" + key + "' (allowed: " + list + ")");
  }
}

double Number(const YAML::Node& node, const Context& ctx) {
  if (!node.IsScalar()) ctx.Fail(node, "expected a number");
  std::istringstream in(node.Scalar());
  in.imbue(std::locale::classic());
  double value = 0;
  if (!(in >> value) || !(in >> std::ws).eof() || !std::isfinite(value)) {
    ctx.Fail(node, "expected a number, got '" + node.Scalar() + "'");
  }
  return value;
}

std::vector<double> NumberList(const YAML::Node& node, const Context& ctx, std::size_t expected) {
  if (!node.IsSequence() || node.size() != expected) {
    ctx.Fail(node, "expected a list of " + std::to_string(expected) + " numbers");
  }
  std::vector<double> out;
  for (std::size_t i = 0; i < node.size(); ++i) out.push_back(Number(node[i], ctx.Index(i)));
  return out;
}

std::string Name(const YAML::Node& node, const Context& ctx) {
  if (!node.IsScalar() || node.Scalar().empty()) ctx.Fail(node, "expected a label name");
  return node.Scalar();
}

std::string KnownLabels(const ColorModel& model) {
  std::string list;
  for (const auto& l : model.labels) list += (list.empty() ? "" : ", ") + l.name;
  return list;
}

int RequireLabel(const ColorModel& model, const YAML::Node& node, const Context& ctx) {
  const std::string name = Name(node, ctx);
  const int index = model.Find(name);
  if (index < 0) ctx.Fail(node, "unknown label '" + name + "' (known: " + KnownLabels(model) + ")");
  return index;
}

void CheckCovariance(const Eigen::Matrix3d& c, const YAML::Node& node, const Context& ctx) {
  if (!c.isApprox(c.transpose(), 1e-9)) ctx.Fail(node, "covariance is not symmetric");
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(c);
  if (eig.eigenvalues().minCoeff() <= 0) {
    std::ostringstream msg;
    msg << "covariance is not positive definite (smallest eigenvalue " << eig.eigenvalues().minCoeff() << ")";
    ctx.Fail(node, msg.str());
  }
}

ColorLabelModel ParseLabel(const YAML::Node& node, const Context& ctx) {
  CheckKeys(node, ctx, {"name", "mean", "stddev", "covariance"});
  ColorLabelModel label;
  if (!node["name"]) ctx.Fail(node, "missing key 'name'");
  label.name = Name(node["name"], ctx.Child("name"));
  if (!node["mean"]) ctx.Fail(node, "missing key 'mean' (hue degrees, saturation, value)");
  const auto mean = NumberList(node["mean"], ctx.Child("mean"), 3);
  if (mean[0] < 0 || mean[0] >= 360 || mean[1] < 0 || mean[1] > 1 || mean[2] < 0 || mean[2] > 1) {
    ctx.Child("mean").Fail(node["mean"], "expected hue in [0, 360) and saturation, value in [0, 1]");
  }
  label.mean = Eigen::Vector3d(mean[0], mean[1], mean[2]);
  if (node["stddev"] && node["covariance"]) ctx.Fail(node, "give either 'stddev' or 'covariance', not both");
  if (node["stddev"]) {
    const auto sd = NumberList(node["stddev"], ctx.Child("stddev"), 3);
    for (double s : sd) {
      if (s <= 0) ctx.Child("stddev").Fail(node["stddev"], "standard deviations must be positive");
    }
    label.covariance = Eigen::Vector3d(sd[0] * sd[0], sd[1] * sd[1], sd[2] * sd[2]).asDiagonal();
  } else if (node["covariance"]) {
    const YAML::Node& cov = node["covariance"];
    const Context cctx = ctx.Child("covariance");
    if (!cov.IsSequence() || cov.size() != 3) cctx.Fail(cov, "expected 3 rows of 3 numbers");
    for (std::size_t r = 0; r < 3; ++r) {
      const auto row = NumberList(cov[r], cctx.Index(r), 3);
      for (std::size_t c = 0; c < 3; ++c) label.covariance(static_cast<int>(r), static_cast<int>(c)) = row[c];
    }
    CheckCovariance(label.covariance, cov, cctx);
  } else {
    ctx.Fail(node, "missing key 'stddev' or 'covariance'");
  }
  return label;
}

Eigen::MatrixXd ResizeSwap(const Eigen::MatrixXd& old, int n) {
  Eigen::MatrixXd out = Eigen::MatrixXd::Ones(n, n);
  const int keep = static_cast<int>(std::min<Eigen::Index>(old.rows(), n));
  out.topLeftCorner(keep, keep) = old.topLeftCorner(keep, keep);
  out.diagonal().setZero();
  return out;
}

}  // namespace

double HueOffset(double from, double to) noexcept {
  double d = std::fmod(from - to, 360.0);
  if (d < -180.0) d += 360.0;
  if (d >= 180.0) d -= 360.0;
  return d;
}

int ColorModel::Find(std::string_view name) const noexcept {
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (labels[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

ColorModel DefaultColorModel() {
  ColorModel model;
  for (const auto& d : kDefaults) {
    ColorLabelModel label;
    label.name = d.name;
    label.mean = Eigen::Vector3d(d.hue, d.sat, d.val);
    label.covariance = Eigen::Vector3d(d.hue_sd * d.hue_sd, d.sat_sd * d.sat_sd, d.val_sd * d.val_sd).asDiagonal();
    model.labels.push_back(label);
  }
  model.swap_cost = ResizeSwap(Eigen::MatrixXd(), model.size());
  for (const auto& s : kDefaultSwaps) {
    const int a = model.Find(s.a), b = model.Find(s.b);
    model.swap_cost(a, b) = model.swap_cost(b, a) = s.cost;
  }
  return model;
}

ColorModel ParseColorModel(std::string_view yaml_text, const std::string& display_name) {
  const Context root{display_name, ""};
  YAML::Node doc;
  try {
    doc = YAML::Load(std::string(yaml_text));
  } catch (const YAML::Exception& e) {
    throw ConfigError(display_name + ":" + std::to_string(e.mark.line + 1) + ":" + std::to_string(e.mark.column + 1) +
                      ": " + e.msg);
  }
  if (!doc.IsMap()) root.Fail(doc, "a colour model is a mapping with 'labels' (and optionally 'base', "
                                   "'swap_costs' or 'swap_matrix')");
  CheckKeys(doc, root, {"base", "labels", "swap_costs", "swap_matrix"});
  ColorModel model;
  std::string base = "default";
  if (doc["base"]) {
    base = Name(doc["base"], root.Child("base"));
    if (base != "default" && base != "none") {
      root.Child("base").Fail(doc["base"], "expected 'default' (extend the built-in labels) or 'none', got '" + base + "'");
    }
  }
  if (base == "default") model = DefaultColorModel();
  model.source = display_name;
  if (doc["labels"]) {
    const YAML::Node& labels = doc["labels"];
    const Context lctx = root.Child("labels");
    if (!labels.IsSequence()) lctx.Fail(labels, "expected a list of labels");
    std::set<std::string> seen;
    for (std::size_t i = 0; i < labels.size(); ++i) {
      ColorLabelModel label = ParseLabel(labels[i], lctx.Index(i));
      if (!seen.insert(label.name).second) lctx.Index(i).Fail(labels[i], "label '" + label.name + "' given twice");
      const int existing = model.Find(label.name);
      if (existing >= 0) {
        model.labels[static_cast<std::size_t>(existing)] = std::move(label);
      } else {
        model.labels.push_back(std::move(label));
      }
    }
  }
  if (model.labels.empty()) root.Fail(doc, "the model has no labels (base: none needs a 'labels' list)");
  model.swap_cost = ResizeSwap(model.swap_cost, model.size());
  if (doc["swap_costs"] && doc["swap_matrix"]) root.Fail(doc, "give either 'swap_costs' or 'swap_matrix', not both");
  if (doc["swap_costs"]) {
    const YAML::Node& costs = doc["swap_costs"];
    const Context sctx = root.Child("swap_costs");
    if (!costs.IsSequence()) sctx.Fail(costs, "expected a list of {between: [a, b], cost: c}");
    for (std::size_t i = 0; i < costs.size(); ++i) {
      const Context ictx = sctx.Index(i);
      CheckKeys(costs[i], ictx, {"between", "cost"});
      const YAML::Node& between = costs[i]["between"];
      if (!between || !between.IsSequence() || between.size() != 2) ictx.Fail(costs[i], "'between' must list two labels");
      const int a = RequireLabel(model, between[0], ictx.Child("between"));
      const int b = RequireLabel(model, between[1], ictx.Child("between"));
      if (a == b) ictx.Child("between").Fail(between, "a label's cost to itself is always 0");
      if (!costs[i]["cost"]) ictx.Fail(costs[i], "missing key 'cost'");
      const double cost = Number(costs[i]["cost"], ictx.Child("cost"));
      if (cost < 0 || cost > 1) ictx.Child("cost").Fail(costs[i]["cost"], "swap costs are in [0, 1]");
      model.swap_cost(a, b) = model.swap_cost(b, a) = cost;
    }
  }
  if (doc["swap_matrix"]) {
    const YAML::Node& m = doc["swap_matrix"];
    const Context mctx = root.Child("swap_matrix");
    const auto n = static_cast<std::size_t>(model.size());
    if (!m.IsSequence() || m.size() != n) {
      mctx.Fail(m, "expected a square matrix of " + std::to_string(n) + " rows, one per label (" + KnownLabels(model) +
                       "), got " + (m.IsSequence() ? std::to_string(m.size()) + " rows" : "no list"));
    }
    for (std::size_t r = 0; r < n; ++r) {
      if (!m[r].IsSequence() || m[r].size() != n) {
        mctx.Index(r).Fail(m[r], "the matrix is not square: expected " + std::to_string(n) + " numbers in this row");
      }
      for (std::size_t c = 0; c < n; ++c) {
        const double v = Number(m[r][c], mctx.Index(r).Index(c));
        if (v < 0 || v > 1) mctx.Index(r).Index(c).Fail(m[r][c], "swap costs are in [0, 1]");
        if (r == c && v != 0) mctx.Index(r).Index(c).Fail(m[r][c], "a label's cost to itself must be 0");
        model.swap_cost(static_cast<int>(r), static_cast<int>(c)) = v;
      }
    }
    for (std::size_t r = 0; r < n; ++r) {
      for (std::size_t c = 0; c < r; ++c) {
        if (model.swap_cost(static_cast<int>(r), static_cast<int>(c)) != model.swap_cost(static_cast<int>(c), static_cast<int>(r))) {
          mctx.Index(r).Index(c).Fail(m[r][c], "the matrix is not symmetric (" + model.labels[r].name + "-" +
                                                    model.labels[c].name + " differs from " + model.labels[c].name + "-" +
                                                    model.labels[r].name + ")");
        }
      }
    }
  }
  return model;
}

ColorModel LoadColorModel(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot open the colour model");
  std::ostringstream text;
  text << in.rdbuf();
  return ParseColorModel(text.str(), path);
}

std::string ColorModelToYaml(const ColorModel& model) {
  std::ostringstream out;
  out.imbue(std::locale::classic());
  out << std::setprecision(9);
  out << "# percas colour model: Gaussians over (hue offset in degrees, saturation, value)\n";
  out << "base: none\nlabels:\n";
  for (const auto& l : model.labels) {
    out << "  - name: " << l.name << "\n    mean: [" << l.mean[0] << ", " << l.mean[1] << ", " << l.mean[2] << "]\n"
        << "    covariance:\n";
    for (int r = 0; r < 3; ++r) {
      out << "      - [" << l.covariance(r, 0) << ", " << l.covariance(r, 1) << ", " << l.covariance(r, 2) << "]\n";
    }
  }
  out << "swap_matrix:  # " << KnownLabels(model) << "\n";
  for (int r = 0; r < model.size(); ++r) {
    out << "  - [";
    for (int c = 0; c < model.size(); ++c) out << (c ? ", " : "") << model.swap_cost(r, c);
    out << "]\n";
  }
  return out.str();
}

ColorLabelModel FitColorLabel(std::string name, const std::vector<Eigen::Vector3f>& hsv_samples) {
  ColorLabelModel label;
  label.name = std::move(name);
  if (hsv_samples.empty()) return label;
  // Hue is averaged as an angle, weighted by saturation: the hue of a
  // nearly grey pixel is noise.
  double sx = 0, sy = 0;
  Eigen::Vector2d sv_sum = Eigen::Vector2d::Zero();
  for (const auto& p : hsv_samples) {
    const double rad = p[0] * std::numbers::pi / 180.0;
    sx += p[1] * std::cos(rad);
    sy += p[1] * std::sin(rad);
    sv_sum += Eigen::Vector2d(p[1], p[2]);
  }
  double hue = std::atan2(sy, sx) * 180.0 / std::numbers::pi;
  if (hue < 0) hue += 360.0;
  if (hue >= 360.0) hue -= 360.0;
  const double n = static_cast<double>(hsv_samples.size());
  label.mean = Eigen::Vector3d(hue, sv_sum[0] / n, sv_sum[1] / n);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : hsv_samples) {
    const Eigen::Vector3d d(HueOffset(p[0], hue), p[1] - label.mean[1], p[2] - label.mean[2]);
    cov += d * d.transpose();
  }
  cov /= n;
  cov += Eigen::Vector3d(1.0, 1e-4, 1e-4).asDiagonal();
  label.covariance = cov;
  return label;
}

}  // namespace percas::annotators
