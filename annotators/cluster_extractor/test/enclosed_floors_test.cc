#include <gtest/gtest.h>

#include <map>

#include "cluster_extractor/cluster_extraction.h"
#include "normal_estimator/normal_estimation.h"
#include "percas/io/pcd_io.h"
#include "plane_annotator/plane_detection.h"
#include "support/test_support.h"

namespace percas::annotators {
namespace {

struct Segmented {
  std::vector<std::uint32_t> truth;
  std::vector<std::vector<int>> clusters;
};

// An unorganized copy: the valid points only, in raster order.
PointCloud Unorganized(const PointCloud& cloud) {
  std::vector<std::size_t> keep;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (PointCloud::IsValid(cloud.positions()[i])) keep.push_back(i);
  }
  PointCloud flat(static_cast<int>(keep.size()), 1);
  flat.EnableLabels();
  for (std::size_t k = 0; k < keep.size(); ++k) {
    flat.positions()[k] = cloud.positions()[keep[k]];
    flat.labels()[k] = cloud.labels()[keep[k]];
  }
  return flat;
}

Segmented SegmentRealFrame(const std::string& path, const ClusterOptions& options, bool unorganized = false) {
  Segmented s;
  PointCloud cloud = unorganized ? Unorganized(ReadPcd(path)) : ReadPcd(path);
  s.truth = cloud.labels();
  EstimateNormals(cloud, {});
  for (const auto& p : DetectPlanes(cloud, std::nullopt, {})) {
    if (p.role == PlaneRole::kSupport) s.clusters = ExtractClusters(cloud, p.coefficients, p.hull, options);
  }
  return s;
}

// The frame segmented with the enclosed-floor step and without it.
struct WithAndWithout {
  Segmented with, without;
};

WithAndWithout SegmentBothWays(const std::string& path, bool unorganized = false) {
  ClusterOptions options;
  WithAndWithout both;
  both.with = SegmentRealFrame(path, options, unorganized);
  options.enclosed_floors = false;
  both.without = SegmentRealFrame(path, options, unorganized);
  return both;
}

// The best IoU of a labelled part with any cluster.
double BestIou(const Segmented& s, std::uint32_t label) {
  std::int64_t points = 0;
  for (std::uint32_t l : s.truth) points += l == label;
  double best = 0;
  for (const auto& c : s.clusters) {
    std::int64_t shared = 0;
    for (int i : c) shared += s.truth[static_cast<std::size_t>(i)] == label;
    best = std::max(best, static_cast<double>(shared) / static_cast<double>(points + static_cast<std::int64_t>(c.size()) - shared));
  }
  return best;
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
  for (const auto& c : with.clusters) {
    std::map<std::uint32_t, std::int64_t> labels;
    for (int i : c) ++labels[with.truth[static_cast<std::size_t>(i)]];
    std::uint32_t main = 0;
    for (const auto& [l, n] : labels) {
      if (!labels.count(main) || n > labels[main]) main = l;
    }
    EXPECT_GE(main, 20u) << "a cluster of " << c.size() << " points that is mostly table";
    EXPECT_GE(BestIou(with, main), 0.5) << "a fragment of part " << main << ": " << c.size() << " points";
  }
}

}  // namespace
}  // namespace percas::annotators
