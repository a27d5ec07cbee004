#include <gtest/gtest.h>

#include <map>

#include "cluster_extractor/cluster_extraction.h"
#include "cluster_extractor/test/real_frame_segmentation.h"
#include "support/test_support.h"

namespace percas::annotators {
namespace {

using cluster_test::BestIou;
using cluster_test::Segmented;
using cluster_test::SegmentRealFrame;

// The frame segmented with the enclosed-floor step and without it. Without
// the surfaces under the band either, which find some floors too (those
// raised clearly above the table's noise).
struct WithAndWithout {
  Segmented with, without;
};

WithAndWithout SegmentBothWays(const std::string& path, bool unorganized = false) {
  ClusterOptions options;
  options.low_parts = false;
  WithAndWithout both;
  both.with = SegmentRealFrame(path, options, unorganized);
  options.enclosed_floors = false;
  both.without = SegmentRealFrame(path, options, unorganized);
  return both;
}

// Real Kinect frame of mOSD: a plastic pot, open side up. Its floor inside
// is 2-10 mm above the table (lower than the clusters' band, so taken for
// the table) and meets the pot's wall at a crease: a part of its own
// (label 44), which is lost without the enclosed-floor step.
TEST(EnclosedFloors, ThePotsFloorInsideIsAPartOfItsOwn) {
  PERCAS_REQUIRE_SHARED(path, "real/mosd-learn/learn36.pcd");
  const auto [with, without] = SegmentBothWays(path);
  EXPECT_GE(BestIou(with, 44), 0.7);
  EXPECT_LT(BestIou(without, 44), 0.1);
  EXPECT_EQ(with.clusters.size(), without.clusters.size() + 1);
  // The pot's walls are what they were.
  EXPECT_NEAR(BestIou(with, 43), BestIou(without, 43), 0.02);
  // With every step on, the floor is a part of its own still.
  EXPECT_GE(BestIou(SegmentRealFrame(path, {}), 44), 0.7);
}

// The same pot in an unorganized copy of the frame: the floor is found
// through a virtual image from the sensor.
TEST(EnclosedFloors, AnUnorganizedCloudsFloorIsFoundThroughAView) {
  PERCAS_REQUIRE_SHARED(path, "real/mosd-learn/learn36.pcd");
  const auto [with, without] = SegmentBothWays(path, true);
  EXPECT_GE(BestIou(with, 44), 0.7);
  EXPECT_LT(BestIou(without, 44), 0.1);
  EXPECT_NEAR(BestIou(with, 43), BestIou(without, 43), 0.02);
}

// A bowl (mOSD learn35): its inside is curved down to its floor, which
// joins the bowl's cluster instead of becoming a fragment; every cluster
// is a labelled part.
TEST(EnclosedFloors, ABowlsCurvedFloorJoinsTheBowl) {
  PERCAS_REQUIRE_SHARED(path, "real/mosd-learn/learn35.pcd");
  const auto [with, without] = SegmentBothWays(path);
  EXPECT_EQ(with.clusters.size(), without.clusters.size());
  // The floor (several hundred points) is in a cluster now.
  auto clustered = [](const Segmented& s) {
    std::size_t n = 0;
    for (const auto& c : s.clusters) n += c.size();
    return n;
  };
  EXPECT_GE(clustered(with), clustered(without) + 300);
  // So with every step on: no cluster is mostly table or a fragment.
  const Segmented defaults = SegmentRealFrame(path, {});
  for (const Segmented* s : {&with, &defaults}) {
    for (const auto& c : s->clusters) {
      std::map<std::uint32_t, std::int64_t> labels;
      for (int i : c) ++labels[s->truth[static_cast<std::size_t>(i)]];
      std::uint32_t main = 0;
      for (const auto& [l, n] : labels) {
        if (!labels.count(main) || n > labels[main]) main = l;
      }
      EXPECT_GE(main, 20u) << "a cluster of " << c.size() << " points that is mostly table";
      EXPECT_GE(BestIou(*s, main), 0.5) << "a fragment of part " << main << ": " << c.size() << " points";
    }
  }
}

}  // namespace
}  // namespace percas::annotators
