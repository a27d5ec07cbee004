#include <gtest/gtest.h>

#include "color_annotator/color_naming.h"
#include "percas/testing/annotator_runner.h"
#include "percas/synth/scene_generator.h"
#include "support/test_support.h"

namespace percas::annotators {
namespace {

TEST(ColorNaming, VocabularyOfPrototypesAndShades) {
  EXPECT_EQ(NameOf({200, 30, 30}), ColorName::kRed);
  EXPECT_EQ(NameOf({140, 21, 21}), ColorName::kRed);  // the same red in shadow (×0.7)
  EXPECT_EQ(NameOf({235, 125, 20}), ColorName::kOrange);
  EXPECT_EQ(NameOf({225, 210, 40}), ColorName::kYellow);
  EXPECT_EQ(NameOf({40, 165, 55}), ColorName::kGreen);
  EXPECT_EQ(NameOf({40, 195, 205}), ColorName::kCyan);
  EXPECT_EQ(NameOf({30, 60, 205}), ColorName::kBlue);
  EXPECT_EQ(NameOf({125, 45, 170}), ColorName::kPurple);
  EXPECT_EQ(NameOf({235, 120, 175}), ColorName::kPink);
  EXPECT_EQ(NameOf({235, 235, 235}), ColorName::kWhite);
  EXPECT_EQ(NameOf({165, 165, 165}), ColorName::kWhite);  // white in shadow
  EXPECT_EQ(NameOf({128, 128, 128}), ColorName::kGrey);
  EXPECT_EQ(NameOf({28, 28, 28}), ColorName::kBlack);
  const Hsv hsv = ToHsv({0, 0, 255});
  EXPECT_FLOAT_EQ(hsv.h, 240.f);
  EXPECT_FLOAT_EQ(hsv.s, 1.f);
}

TEST(ColorNaming, SeveralLabelsOnlyWhereTheObjectIsMultiColoured) {
  std::vector<Rgb> colors;
  std::vector<int> indices;
  for (int i = 0; i < 100; ++i) {
    colors.push_back(i < 70 ? Rgb{200, 30, 30} : (i < 95 ? Rgb{235, 235, 235} : Rgb{30, 60, 205}));
    indices.push_back(i);
  }
  const ColorSummary summary = SummarizeColors(colors, indices, 0.2f);
  ASSERT_EQ(summary.colors.size(), 2u);  // 5 % blue is below min_ratio
  EXPECT_EQ(summary.colors[0], ColorName::kRed);
  EXPECT_EQ(summary.colors[1], ColorName::kWhite);
  EXPECT_FLOAT_EQ(summary.ratios[0], 0.7f);
  EXPECT_FLOAT_EQ(summary.ratios[1], 0.25f);
  float sum = 0;
  for (float b : summary.histogram) sum += b;
  EXPECT_NEAR(sum, 1.f, 1e-5f);
}

TEST(ColorAnnotator, NamesEveryObjectOfSyntheticScenes) {
  testing::AnnotatorRunner normals("NormalEstimator");
  testing::AnnotatorRunner planes("PlaneAnnotator", "{min_inliers: 500}");
  testing::AnnotatorRunner clusters("ClusterExtractor");
  testing::AnnotatorRunner colors("ColorAnnotator");
  int right = 0, total = 0;
  for (std::uint64_t seed = 300; seed < 306; ++seed) {
    synth::RenderedFrame frame = synth::Render(synth::RandomScene(seed, {320, 240, 2, 6, false}));
    Cas cas = test::MakeCas(std::move(frame.cloud));
    cas.camera_to_world() = frame.spec.camera_to_world;
    for (auto* step : {&normals, &planes, &clusters, &colors}) ASSERT_TRUE(step->Process(cas).ok());
    for (const auto& h : cas.hypotheses()) {
      const auto shown = synth::MajorityLabelOf(frame.labels, h.indices());
      if (shown.label < synth::kFirstObjectLabel) continue;
      const auto& truth = frame.objects[shown.label - synth::kFirstObjectLabel];
      const auto* named = h.Find<ColorLabels>();
      ASSERT_NE(named, nullptr);
      ++total;
      right += named->colors.front() == truth.spec.color;
    }
  }
  ASSERT_GT(total, 10);
  EXPECT_GE(static_cast<double>(right) / total, 0.95) << right << " of " << total;
}

}  // namespace
}  // namespace percas::annotators
