#include "color_naming.h"
#include "percas/annotator/annotator_spec.h"
#include "percas/plugin.h"

namespace percas::annotators {

class ColorAnnotator final : public Annotator {
 public:
  static void Declare(AnnotatorSpec<ColorAnnotator>& spec) {
    spec.Doc("Symbolic colours of each hypothesis with the share of its points, and its "
             "12 × 4 × 4 HSV histogram (percas.ColorLabels).");
    spec.Reads(View::kCloud).Reads(View::kHypotheses).Writes<ColorLabels>();
    spec.Attribute<ColorName>("color", "percas.ColorLabels.colors", "colours covering a significant share of the object");
    spec.Param("min_ratio", &ColorAnnotator::min_ratio_,
               "a second or further colour is named when it covers at least this share of the points")
        .Range(0.0, 1.0);
  }

  Status Process(Cas& cas) override {
    const PointCloud& cloud = cas.RequireCloud();
    if (!cloud.has_colors()) return Status::Error("the cloud has no colours");
    for (auto& hypothesis : cas.hypotheses()) {
      ColorSummary summary = SummarizeColors(cloud.colors(), hypothesis.indices(), static_cast<float>(min_ratio_));
      if (summary.colors.empty()) continue;
      ColorLabels labels;
      labels.colors = std::move(summary.colors);
      labels.ratios = std::move(summary.ratios);
      labels.hsv_histogram = NumericArray::FromVector(summary.histogram, {kHueBins, kSatBins, kValBins});
      const float confidence = labels.ratios.front();
      cas.Annotate(hypothesis, std::move(labels), confidence);
    }
    return Status::Ok();
  }

 private:
  double min_ratio_ = 0.2;
};

PERCAS_REGISTER_ANNOTATOR(ColorAnnotator, "ColorAnnotator");

}  // namespace percas::annotators
