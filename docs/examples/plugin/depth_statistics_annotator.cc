// The adapter: declares the annotator to percas and calls the algorithm.
#include <percas/annotator/annotator_spec.h>
#include <percas/plugin.h>

#include "depth_statistics.h"

namespace depth_statistics {

// A type of this plugin's own, declared once: its features are what the
// JSON output, the memory and `percas describe --types` see.
struct DepthStats : percas::FeatureStructureOf<DepthStats> {
  static constexpr std::string_view kTypeName = "example.DepthStats";
  static constexpr int kTypeVersion = 1;
  static constexpr std::string_view kTypeDoc = "Depth range of the measured points.";
  double min_depth = 0, median_depth = 0, max_depth = 0;
  void Serialize(percas::FeatureVisitor& v) {
    v("min_depth", min_depth, "metres");
    v("median_depth", median_depth, "metres");
    v("max_depth", max_depth, "metres");
  }
};

class DepthStatistics final : public percas::Annotator {
 public:
  static void Declare(percas::AnnotatorSpec<DepthStatistics>& spec) {
    spec.Doc("Minimum, median and maximum depth of the cloud's measured points.");
    spec.Reads(percas::View::kCloud).Writes<DepthStats>();
    spec.Param("drop_empty", &DepthStatistics::drop_empty_, "drop frames without any measurement");
  }

  percas::Status Process(percas::Cas& cas) override {
    const auto summary = Summarize(cas.RequireCloud());
    if (!summary) {
      return drop_empty_ ? percas::Status::DropFrame("no measured points") : percas::Status::Ok();
    }
    DepthStats stats;
    stats.min_depth = summary->min;
    stats.median_depth = summary->median;
    stats.max_depth = summary->max;
    cas.Annotate(stats);
    return percas::Status::Ok();
  }

 private:
  bool drop_empty_ = true;
};

PERCAS_REGISTER_TYPE(DepthStats);
PERCAS_REGISTER_ANNOTATOR(DepthStatistics, "DepthStatistics");

}  // namespace depth_statistics
