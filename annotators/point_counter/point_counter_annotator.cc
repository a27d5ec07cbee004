// PointCounter: the minimal example annotator. It shows the whole plugin
// contract in one page: declaration, parameters (its Options struct in
// point_counter.h), process, registration.
#include "percas/annotator/annotator_spec.h"
#include "percas/plugin.h"
#include "point_count.h"
#include "point_counter.h"

namespace percas::annotators {

class PointCounter final : public Annotator {
 public:
  static void Declare(AnnotatorSpec<PointCounter>& spec) {
    spec.Doc("Counts the points of the cloud that hold a measurement between min_depth and "
             "max_depth, and drops frames with too few of them.");
    spec.Reads(View::kCloud).Writes<PointCount>();
    spec.Options(&PointCounter::options_);
  }

  Status Process(Cas& cas) override {
    const PointCountResult counts = CountPoints(cas.RequireCloud(), options_.min_depth, options_.max_depth);
    PointCount annotation;
    annotation.total = counts.total;
    annotation.finite = counts.finite;
    annotation.in_range = counts.in_range;
    annotation.valid_fraction =
        counts.total > 0 ? static_cast<double>(counts.in_range) / static_cast<double>(counts.total) : 0.0;
    const double fraction = annotation.valid_fraction;
    cas.Annotate(std::move(annotation));
    if (fraction < options_.min_valid_fraction) {
      return Status::DropFrame("only " + std::to_string(fraction) + " of the points are valid (min_valid_fraction " +
                               std::to_string(options_.min_valid_fraction) + ")");
    }
    return Status::Ok();
  }

 private:
  PointCounterOptions options_;
};

PERCAS_REGISTER_ANNOTATOR(PointCounter, "PointCounter");
PERCAS_REGISTER_TYPE(PointCount);

}  // namespace percas::annotators
