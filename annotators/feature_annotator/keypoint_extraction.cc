#include "keypoint_extraction.h"

#include <algorithm>
#include <opencv2/core.hpp>

namespace percas::annotators {

KeypointExtractor::KeypointExtractor(const KeypointOptions& options) : options_(options) {
  if (options.detector == KeypointDetector::kOrb) {
    detector_ = cv::ORB::create(options.max_keypoints, 1.2f, 4, options.patch_size, 0, 2,
                                cv::ORB::HARRIS_SCORE, options.patch_size, 12);
  } else {
    detector_ = cv::BRISK::create(20, 3);
  }
}

KeypointSet KeypointExtractor::Extract(const cv::Mat& grey, const std::vector<int>& pixels) const {
  KeypointSet out;
  if (pixels.empty() || grey.empty()) return out;
  int x0 = grey.cols, y0 = grey.rows, x1 = -1, y1 = -1;
  for (int p : pixels) {
    const int x = p % grey.cols, y = p / grey.cols;
    x0 = std::min(x0, x);
    y0 = std::min(y0, y);
    x1 = std::max(x1, x);
    y1 = std::max(y1, y);
  }
  const int pad = options_.patch_size;
  const cv::Rect crop(cv::Point(std::max(0, x0 - pad), std::max(0, y0 - pad)),
                      cv::Point(std::min(grey.cols, x1 + pad + 1), std::min(grey.rows, y1 + pad + 1)));
  cv::Mat mask = cv::Mat::zeros(crop.size(), CV_8U);
  for (int p : pixels) mask.at<std::uint8_t>(p / grey.cols - crop.y, p % grey.cols - crop.x) = 255;

  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  detector_->detectAndCompute(grey(crop), mask, keypoints, descriptors);
  if (keypoints.empty() || descriptors.empty()) return out;
  if (static_cast<int>(keypoints.size()) > options_.max_keypoints) {
    // BRISK has no limit of its own; keep the strongest (descriptor rows follow keypoints).
    std::vector<int> order(keypoints.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int b) { return keypoints[a].response > keypoints[b].response; });
    order.resize(options_.max_keypoints);
    std::vector<cv::KeyPoint> kept;
    cv::Mat kept_descriptors(static_cast<int>(order.size()), descriptors.cols, descriptors.type());
    for (std::size_t i = 0; i < order.size(); ++i) {
      kept.push_back(keypoints[order[i]]);
      descriptors.row(order[i]).copyTo(kept_descriptors.row(static_cast<int>(i)));
    }
    keypoints = std::move(kept);
    descriptors = kept_descriptors;
  }
  out.count = static_cast<int>(keypoints.size());
  out.descriptor_bytes = descriptors.cols;
  out.keypoints.reserve(keypoints.size() * 5);
  for (const auto& k : keypoints) {
    out.keypoints.insert(out.keypoints.end(), {k.pt.x + static_cast<float>(crop.x), k.pt.y + static_cast<float>(crop.y),
                                               k.size, k.angle, k.response});
  }
  out.descriptors.resize(static_cast<std::size_t>(out.count) * out.descriptor_bytes);
  for (int r = 0; r < out.count; ++r) {
    std::copy_n(descriptors.ptr<std::uint8_t>(r), out.descriptor_bytes,
                out.descriptors.data() + static_cast<std::size_t>(r) * out.descriptor_bytes);
  }
  return out;
}

}  // namespace percas::annotators
