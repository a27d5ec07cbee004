#pragma once

#include "percas/types/feature_structure.h"

namespace percas {

enum class KeypointDetector { kOrb, kBrisk };
PERCAS_ENUM_NAMES(KeypointDetector, "orb", "brisk")

// Binary keypoint descriptors of a hypothesis' image region: what identity
// resolution and instance recognition compare when geometry and colour tie.
struct ImageFeatures : FeatureStructureOf<ImageFeatures> {
  static constexpr std::string_view kTypeName = "percas.ImageFeatures";
  static constexpr int kTypeVersion = 1;
  static constexpr std::string_view kTypeDoc =
      "Keypoints and binary descriptors (ORB or BRISK, OpenCV) on the image pixels of a "
      "hypothesis.";

  KeypointDetector detector = KeypointDetector::kOrb;
  NumericArray keypoints;    // float32 [n, 5]: x, y, size, angle, response
  NumericArray descriptors;  // uint8 [n, bytes]

  void Serialize(FeatureVisitor& v) {
    v("detector", detector, "which detector and descriptor");
    v("keypoints", keypoints,
      "float32 [n, 5]: x, y (full-image pixels), diameter in pixels, angle in degrees, response");
    v("descriptors", descriptors, "uint8 [n, bytes]: one binary descriptor per keypoint (Hamming distance)");
  }
};

}  // namespace percas
