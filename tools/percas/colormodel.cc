#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>

#include "graph_cut_color_segmentation/color_model.h"
#include "color_annotator/color_naming.h"
#include "commands.h"
#include "percas/error.h"
#include "percas/io/image_io.h"
#include "percas/io/pcd_io.h"

namespace percas::cli {
namespace {

// labels.yaml: mask value → label name, e.g. "101: red".
std::map<std::uint32_t, std::string> ReadMaskLabels(const std::string& path) {
  YAML::Node doc;
  try {
    doc = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw ConfigError(path + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  if (!doc.IsMap() || doc.size() == 0) {
    throw ConfigError(path + ": expected a mapping of mask values to colour label names, e.g. '101: red'");
  }
  std::map<std::uint32_t, std::string> out;
  for (const auto& kv : doc) {
    const std::string where = path + ":" + std::to_string(kv.first.Mark().line + 1) + ":" +
                              std::to_string(kv.first.Mark().column + 1);
    std::uint32_t value = 0;
    try {
      const long long v = std::stoll(kv.first.Scalar());
      if (v <= 0 || v > 65535 || std::to_string(v) != kv.first.Scalar()) throw std::out_of_range("range");
      value = static_cast<std::uint32_t>(v);
    } catch (const std::exception&) {
      throw ConfigError(where + ": '" + kv.first.Scalar() + "' is not a mask value (1-65535)");
    }
    if (!kv.second.IsScalar() || kv.second.Scalar().empty()) throw ConfigError(where + ": expected a label name");
    out[value] = kv.second.Scalar();
  }
  return out;
}

// Per pixel: the colour and the mask value (0 = unlabelled).
struct LabelledPixels {
  std::vector<Rgb> colors;
  std::vector<std::uint32_t> mask;
};

LabelledPixels ReadFrame(const std::string& frame, const std::string& masks) {
  LabelledPixels out;
  const std::filesystem::path path(frame);
  int width = 0, height = 0;
  bool cloud_labels = false;
  if (path.extension() == ".pcd") {
    PointCloud cloud = ReadPcd(frame);
    if (!cloud.has_colors()) throw IoError(frame + ": the cloud has no colours to learn from");
    out.colors = cloud.colors();
    width = cloud.width();
    height = cloud.height();
    if (masks.empty()) {
      if (!cloud.has_labels()) throw IoError(frame + ": no --masks given and the cloud has no label field");
      out.mask = cloud.labels();
      cloud_labels = true;
    }
  } else {
    const Image image = ReadColorImage(frame);
    width = image.width();
    height = image.height();
    out.colors.resize(static_cast<std::size_t>(width) * height);
    for (std::size_t i = 0; i < out.colors.size(); ++i) {
      for (int c = 0; c < 3; ++c) out.colors[i][c] = image.data()[i * 3 + static_cast<std::size_t>(c)];
    }
    if (masks.empty()) throw ConfigError(frame + ": a colour image needs --masks DIR");
  }
  if (!cloud_labels) {
    const std::string mask_path = (std::filesystem::path(masks) / (path.stem().string() + ".png")).string();
    const Image mask = ReadDepthImage(mask_path);
    if (mask.width() != width || mask.height() != height) {
      throw IoError(mask_path + ": the mask is " + std::to_string(mask.width()) + "×" + std::to_string(mask.height()) +
                    ", the frame " + frame + " is " + std::to_string(width) + "×" + std::to_string(height));
    }
    out.mask.resize(out.colors.size());
    const auto* values = reinterpret_cast<const std::uint16_t*>(mask.data());
    for (std::size_t i = 0; i < out.mask.size(); ++i) out.mask[i] = values[i];
  }
  return out;
}

}  // namespace

int ColorModelLearn(const ColorModelArguments& args) {
  const auto mask_labels = ReadMaskLabels(args.labels);
  std::map<std::string, std::vector<Eigen::Vector3f>> samples;
  for (const auto& frame : args.frames) {
    const LabelledPixels pixels = ReadFrame(frame, args.masks);
    for (std::size_t i = 0; i < pixels.colors.size(); ++i) {
      const auto it = mask_labels.find(pixels.mask[i]);
      if (it == mask_labels.end()) continue;
      const annotators::Hsv hsv = annotators::ToHsv(pixels.colors[i]);
      samples[it->second].emplace_back(hsv.h, hsv.s, hsv.v);
    }
  }
  annotators::ColorModel model;
  if (args.base == "default") model = annotators::DefaultColorModel();
  const int kept = model.size();
  for (const auto& [name, values] : samples) {
    if (values.size() < static_cast<std::size_t>(args.min_samples)) {
      std::cerr << "percas colormodel: label '" << name << "' has " << values.size() << " labelled pixels (fewer than "
                << args.min_samples << "); not learned\n";
      continue;
    }
    annotators::ColorLabelModel label = annotators::FitColorLabel(name, values);
    const int existing = model.Find(name);
    if (existing >= 0) {
      model.labels[static_cast<std::size_t>(existing)] = std::move(label);
    } else {
      model.labels.push_back(std::move(label));
    }
    std::cerr << "percas colormodel: " << name << " from " << values.size() << " pixels\n";
  }
  if (model.size() < 2) {
    std::cerr << "percas colormodel: fewer than two labels learned; nothing written\n";
    return kExitFailure;
  }
  // Learned labels that are new cost 1 to swap with every other label.
  Eigen::MatrixXd swap = Eigen::MatrixXd::Ones(model.size(), model.size());
  if (kept > 0) swap.topLeftCorner(kept, kept) = model.swap_cost;
  swap.diagonal().setZero();
  model.swap_cost = swap;
  const std::string text = annotators::ColorModelToYaml(model);
  annotators::ParseColorModel(text, args.output);  // what we write must read back
  std::ofstream out(args.output, std::ios::binary);
  out << text;
  if (!out) throw IoError(args.output + ": cannot write the colour model");
  return kExitOk;
}

}  // namespace percas::cli
