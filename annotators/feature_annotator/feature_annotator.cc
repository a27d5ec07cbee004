#include <memory>
#include <opencv2/imgproc.hpp>

#include "keypoint_extraction.h"
#include "percas/annotator/annotator_spec.h"
#include "percas/plugin.h"

namespace percas::annotators {

class FeatureAnnotator final : public Annotator {
 public:
  static void Declare(AnnotatorSpec<FeatureAnnotator>& spec) {
    spec.Doc("ORB or BRISK keypoints and binary descriptors (OpenCV) on each hypothesis' pixels "
             "(percas.ImageFeatures). Reads the colour image when it has the cloud's size, else "
             "the organized cloud's colours; an unorganized cloud without an image has no pixels "
             "to describe and gets no features.");
    spec.Reads(View::kCloud).Reads(View::kHypotheses).ReadsOptional(View::kColor).Writes<ImageFeatures>();
    spec.Options(&FeatureAnnotator::options_);
    spec.Param("min_pixels", &FeatureAnnotator::min_pixels_,
               "hypotheses with fewer image pixels are not described").Range(1, 1000000);
  }

  Status Open() override {
    extractor_ = std::make_unique<KeypointExtractor>(options_);
    return Status::Ok();
  }

  Status Process(Cas& cas) override {
    const PointCloud& cloud = cas.RequireCloud();
    cv::Mat grey;
    if (cas.color() && cas.color()->format() == PixelFormat::kRgb8 && cas.color()->width() == cloud.width() &&
        cas.color()->height() == cloud.height()) {
      const cv::Mat rgb(cas.color()->height(), cas.color()->width(), CV_8UC3,
                        const_cast<std::uint8_t*>(cas.color()->data()));
      cv::cvtColor(rgb, grey, cv::COLOR_RGB2GRAY);
    } else if (cloud.organized() && cloud.has_colors()) {
      const cv::Mat rgb(cloud.height(), cloud.width(), CV_8UC3, const_cast<Rgb*>(cloud.colors().data()));
      cv::cvtColor(rgb, grey, cv::COLOR_RGB2GRAY);
    } else {
      return Status::Ok();
    }
    for (auto& h : cas.hypotheses()) {
      if (static_cast<std::int64_t>(h.indices().size()) < min_pixels_) continue;
      KeypointSet set = extractor_->Extract(grey, h.indices());
      if (set.count == 0) continue;
      ImageFeatures features;
      features.detector = options_.detector;
      features.keypoints = NumericArray::FromVector(set.keypoints, {set.count, 5});
      features.descriptors = NumericArray::FromVector(set.descriptors, {set.count, set.descriptor_bytes});
      cas.Annotate(h, std::move(features), 1.0f);
    }
    return Status::Ok();
  }

 private:
  KeypointOptions options_;
  std::int64_t min_pixels_ = 50;
  std::unique_ptr<KeypointExtractor> extractor_;
};

PERCAS_REGISTER_ANNOTATOR(FeatureAnnotator, "FeatureAnnotator");

}  // namespace percas::annotators
