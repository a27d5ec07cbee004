#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "oriented_box.h"
#include "point_grid.h"
#include "primitive_decomposition.h"
#include "recognition_options.h"

namespace percas::annotators::psorr {

// A model: its decomposition (in model coordinates) and its name.
struct ModelEntry {
  std::string name;
  PrimitiveGraph graph;
  double primitives_volume = 0;  // sum of the primitives' box volumes
  std::shared_ptr<const PointGrid> surface;  // the model's points, for the final checks
  std::vector<Eigen::Vector3d> points, normals;
};

struct ModelPair {
  int model = 0;
  int first = 0, second = 0;  // the model's primitives the two points lie on
  Eigen::Isometry3d frame = Eigen::Isometry3d::Identity();  // F_uv: pair frame to model coordinates
};

// A model library: models and the hash table of their oriented point
// pairs. Model pairs are sampled from points of every pair of distinct
// model planes, so that any two visible faces of a partial view find them.
class ModelLibrary {
 public:
  explicit ModelLibrary(RecognitionOptions options = {}) : options_(std::move(options)) {}

  // Decomposes a model given as oriented points (model coordinates) and adds
  // its pairs to the table; returns the model's index.
  int Add(const std::string& name, const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals);

  const std::vector<ModelEntry>& models() const noexcept { return models_; }
  std::size_t pair_count() const noexcept { return pairs_; }
  const RecognitionOptions& options() const noexcept { return options_; }
  const std::vector<ModelPair>* Find(std::uint64_t key) const;

 private:
  RecognitionOptions options_;
  std::vector<ModelEntry> models_;
  std::unordered_map<std::uint64_t, std::vector<ModelPair>> table_;
  std::size_t pairs_ = 0;
};

// The hash key of an oriented point pair (0 when the pair has no stable frame).
std::uint64_t PairKey(const Eigen::Vector3d& pu, const Eigen::Vector3d& nu, const Eigen::Vector3d& pv,
                      const Eigen::Vector3d& nv, const PairFeatureOptions& options);
// F_uv: origin pu, x along nu, y towards pv across nu.
Eigen::Isometry3d PairFrame(const Eigen::Vector3d& pu, const Eigen::Vector3d& nu, const Eigen::Vector3d& pv);

// A primitive's box as the library's volumes and the verification measure
// it: planes' boxes get a minimum thickness (a face sampled without noise
// has none).
OrientedBox3 VerificationBox(const Primitive& p, double thickness);

}  // namespace percas::annotators::psorr
