// Scoring hypotheses against a rendered frame's ground truth, shared by the
// tests and the benchmarks.
#include <algorithm>
#include <map>

#include "percas/cas/cas.h"
#include "percas/synth/scene_generator.h"

namespace percas::synth {

MajorityLabel MajorityLabelOf(const Image& labels, const std::vector<int>& indices) {
  const auto* values = reinterpret_cast<const std::uint16_t*>(labels.data());
  std::map<std::uint16_t, std::int64_t> votes;
  for (int i : indices) ++votes[values[i]];
  MajorityLabel best;
  for (const auto& [label, count] : votes) {
    if (count > best.count) best = MajorityLabel{label, count};
  }
  return best;
}

std::vector<double> BestHypothesisIou(const Cas& cas, const RenderedFrame& frame) {
  const auto* labels = reinterpret_cast<const std::uint16_t*>(frame.labels.data());
  std::map<std::uint16_t, std::int64_t> truth_points;
  for (std::size_t i = 0; i < frame.cloud.size(); ++i) {
    if (PointCloud::IsValid(frame.cloud.positions()[i])) ++truth_points[labels[i]];
  }
  std::vector<double> best(frame.objects.size(), 0.0);
  for (std::size_t k = 0; k < frame.objects.size(); ++k) {
    const auto label = frame.objects[k].label;
    for (const auto& h : cas.hypotheses()) {
      std::int64_t shared = 0;
      for (int i : h.indices()) shared += labels[i] == label;
      best[k] = std::max(best[k], static_cast<double>(shared) /
                                      static_cast<double>(truth_points[label] + static_cast<std::int64_t>(h.indices().size()) - shared));
    }
  }
  return best;
}

int HypothesesMostlyOn(const Cas& cas, const RenderedFrame& frame, std::uint16_t label, std::size_t min_points) {
  const auto* labels = reinterpret_cast<const std::uint16_t*>(frame.labels.data());
  int on_it = 0;
  for (const auto& h : cas.hypotheses()) {
    std::size_t shared = 0;
    for (int i : h.indices()) shared += labels[i] == label;
    on_it += h.indices().size() >= min_points && 2 * shared > h.indices().size();
  }
  return on_it;
}

}  // namespace percas::synth
