// The adapter: declares the annotator to percas and calls the algorithm.
#include <percas/annotator/annotator_spec.h>
#include <percas/plugin.h>

#include "depth_stats.h"
#include "depth_statistics.h"

namespace depth_statistics {

class DepthStatistics final : public percas::Annotator {
 public:
  static void Declare(percas::AnnotatorSpec<DepthStatistics>& spec) {
    spec.Doc("Minimum, median and maximum depth of the cloud's measured points.");
    spec.Reads(percas::View::kCloud).Writes<DepthStats>();
    spec.Options(&DepthStatistics::options_);
  }

  percas::Status Process(percas::Cas& cas) override {
    const auto summary = Summarize(cas.RequireCloud());
    if (!summary) {
      return options_.drop_empty ? percas::Status::DropFrame("no measured points") : percas::Status::Ok();
    }
    DepthStats stats;
    stats.min_depth = summary->min;
    stats.median_depth = summary->median;
    stats.max_depth = summary->max;
    cas.Annotate(stats);
    return percas::Status::Ok();
  }

 private:
  DepthStatisticsOptions options_;
};

PERCAS_REGISTER_TYPE(DepthStats);
PERCAS_REGISTER_ANNOTATOR(DepthStatistics, "DepthStatistics");

}  // namespace depth_statistics
