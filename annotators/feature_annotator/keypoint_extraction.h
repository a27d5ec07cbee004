#pragma once

#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <opencv2/features2d.hpp>
#include <vector>

#include "percas/typesystem/image_features.h"

namespace percas::annotators {

struct KeypointOptions {
  KeypointDetector detector = KeypointDetector::kOrb;
  int max_keypoints = 150;  // per hypothesis
  int patch_size = 31;      // ORB patch (and border kept free of detections), pixels

  template <class V>
  void Serialize(V& v) {
    v.Param("detector", detector, "keypoint detector and descriptor");
    v.Param("max_keypoints", max_keypoints, "strongest keypoints kept per hypothesis")
        .Range(1, 5000);
    v.Param("patch_size", patch_size, "ORB patch size in pixels").Range(7, 63);
  }
};

// Keypoints of one image region: `keypoints` holds count × {x, y, size,
// angle, response} in full-image pixels, `descriptors` count × bytes.
struct KeypointSet {
  int count = 0;
  int descriptor_bytes = 0;
  std::vector<float> keypoints;
  std::vector<std::uint8_t> descriptors;
};

// Detects and describes keypoints that lie on `pixels` (row-major indices
// into `grey`). Works on a crop around them, padded so that descriptors of
// keypoints at the object's edge still see their whole patch: the cost is
// proportional to the object's size, not the image's.
class KeypointExtractor {
 public:
  explicit KeypointExtractor(const KeypointOptions& options);
  KeypointSet Extract(const cv::Mat& grey, const std::vector<int>& pixels) const;

 private:
  KeypointOptions options_;
  cv::Ptr<cv::Feature2D> detector_;
};

}  // namespace percas::annotators
