// PointCounter: the minimal example annotator. It shows the whole plugin
// contract in one page: declaration, parameters, process, registration.
#include "percas/annotator/annotator_spec.h"
#include "percas/plugin.h"
#include "point_count.h"
#include "point_counter.h"

namespace percas::point_counter {

class PointCounter final : public Annotator {
 public:
  static void Declare(AnnotatorSpec<PointCounter>& spec) {
    spec.Doc("Counts the points of the cloud that hold a measurement between min_depth and "
             "max_depth, and drops frames with too few of them.");
    spec.Reads(View::kCloud).Writes<PointCount>();
    spec.Param("min_depth", &PointCounter::min_depth_, "nearest counted depth (z), metres")
        .Range(0.0, 100.0);
    spec.Param("max_depth", &PointCounter::max_depth_, "farthest counted depth (z), metres")
        .Range(0.0, 100.0);
    spec.Param("min_valid_fraction", &PointCounter::min_valid_fraction_,
               "frames whose fraction of counted points is below this are dropped")
        .Range(0.0, 1.0);
  }

  Status Open() override {
    if (min_depth_ > max_depth_) {
      return Status::Error("min_depth (" + std::to_string(min_depth_) + ") is above max_depth (" +
                           std::to_string(max_depth_) + ")");
    }
    return Status::Ok();
  }

  Status Process(Cas& cas) override {
    const PointCountResult counts = CountPoints(cas.RequireCloud(), min_depth_, max_depth_);
    PointCount annotation;
    annotation.total = counts.total;
    annotation.finite = counts.finite;
    annotation.in_range = counts.in_range;
    annotation.valid_fraction =
        counts.total > 0 ? static_cast<double>(counts.in_range) / static_cast<double>(counts.total) : 0.0;
    const double fraction = annotation.valid_fraction;
    cas.Annotate(std::move(annotation));
    if (fraction < min_valid_fraction_) {
      return Status::DropFrame("only " + std::to_string(fraction) + " of the points are valid (min_valid_fraction " +
                               std::to_string(min_valid_fraction_) + ")");
    }
    return Status::Ok();
  }

 private:
  double min_depth_ = 0.0;
  double max_depth_ = 10.0;
  double min_valid_fraction_ = 0.0;
};

PERCAS_REGISTER_ANNOTATOR(PointCounter, "PointCounter");
PERCAS_REGISTER_TYPE(PointCount);

}  // namespace percas::point_counter
