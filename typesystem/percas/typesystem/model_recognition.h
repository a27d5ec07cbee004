#pragma once

#include <Eigen/Core>
#include <string>

#include "percas/types/feature_structure.h"

namespace percas {

// A library model recognised in a hypothesis, with its 6-DoF pose.
struct ModelRecognition : FeatureStructureOf<ModelRecognition> {
  static constexpr std::string_view kTypeName = "percas.ModelRecognition";
  static constexpr int kTypeVersion = 1;
  static constexpr std::string_view kTypeDoc =
      "A model of a recognition library found in a hypothesis (PSORR), with the pose taking model "
      "coordinates to sensor coordinates and its verification score.";

  std::string model;
  double score = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector4d orientation = Eigen::Vector4d(0, 0, 0, 1);

  void Serialize(FeatureVisitor& v) {
    v("model", model, "name of the model in the library");
    v("score", score, "intersection volume of model and scene primitives' boxes / the model primitives' volume");
    v("position", position, "model origin in the sensor frame, metres");
    v("orientation", orientation, "model axes in the sensor frame as a unit quaternion qx, qy, qz, qw");
  }
};

}  // namespace percas
