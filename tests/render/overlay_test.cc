#include "percas/render/overlay.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>
#include <string>

#include "percas/cas/cas.h"
#include "percas/engine.h"
#include "percas/pipeline/pipeline_loader.h"
#include "percas/registry.h"
#include "percas/synth/scene_generator.h"
#include "percas/typesystem/color_labels.h"
#include "percas/typesystem/object_identity.h"
#include "percas/typesystem/plane.h"
#include "percas/typesystem/shape_label.h"
#include "support/test_support.h"

namespace percas {
namespace {

Rgb At(const Image& image, int pixel) { return reinterpret_cast<const Rgb*>(image.data())[pixel]; }

Cas CasOf(const synth::RenderedFrame& frame, bool with_color) {
  Cas cas;
  cas.cloud() = frame.cloud;
  if (with_color) cas.color() = frame.color;
  return cas;
}

class OverlayOnGeneratedScenes : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    registry_ = new Registry;
    registry_->LoadDefaultPlugins();
  }
  static void TearDownTestSuite() { delete registry_; }
  static Registry* registry_;
};
Registry* OverlayOnGeneratedScenes::registry_ = nullptr;

// Drawn at full tint, a pixel an object tinted has that object's colour
// exactly; it must lie on the object's ground-truth mask.
TEST_F(OverlayOnGeneratedScenes, TintedPixelsLieInsideEachObjectsGroundTruthMask) {
  Engine engine(LoadPipeline(test::SourceDir() + "/pipelines/tabletop.yaml", *registry_), *registry_);
  std::size_t objects_checked = 0;
  for (std::uint64_t seed : {3u, 8u, 21u}) {
    const synth::RenderedFrame frame = synth::Render(synth::RandomScene(seed));
    Cas cas = CasOf(frame, true);
    engine.Process(cas);
    ASSERT_GE(cas.hypotheses().size(), 2u) << "seed " << seed;
    OverlayScene scene = OverlaySceneOf(cas);
    ASSERT_EQ(scene.background.width(), 640);
    ASSERT_EQ(scene.objects.size(), cas.hypotheses().size());
    // The colours follow the identities, which are minted afresh each run:
    // fixed keys keep two objects from sharing a colour by chance (a
    // clean-clone run on 2026-12-24 drew two alike).
    for (std::size_t j = 0; j < scene.objects.size(); ++j) scene.objects[j].key = "object " + std::to_string(j);
    OverlayOptions tint_only;
    tint_only.tint = 1.0f;
    tint_only.boxes = tint_only.labels = tint_only.support_outlines = false;
    const Image drawn = DrawOverlay(scene, tint_only);

    std::map<Rgb, std::size_t> object_of_color;
    for (std::size_t j = 0; j < scene.objects.size(); ++j) object_of_color[OverlayColor(scene.objects[j].key)] = j;
    ASSERT_EQ(object_of_color.size(), scene.objects.size()) << "two objects share a colour";
    std::vector<std::size_t> tinted(scene.objects.size()), inside(scene.objects.size());
    const auto* truth = reinterpret_cast<const std::uint16_t*>(frame.labels.data());
    for (int p = 0; p < 640 * 480; ++p) {
      const Rgb c = At(drawn, p);
      const auto it = object_of_color.find(c);
      if (it == object_of_color.end() || c == At(scene.background, p)) continue;
      const std::size_t j = it->second;
      ++tinted[j];
      const auto label = synth::MajorityLabelOf(frame.labels, cas.hypotheses()[j].indices()).label;
      inside[j] += truth[p] == label;
    }
    for (std::size_t j = 0; j < scene.objects.size(); ++j) {
      const auto label = synth::MajorityLabelOf(frame.labels, cas.hypotheses()[j].indices()).label;
      if (label < synth::kFirstObjectLabel) continue;  // a table fragment taken for an object
      ASSERT_GT(tinted[j], 100u) << "seed " << seed << " object " << j;
      EXPECT_GE(static_cast<double>(inside[j]) / static_cast<double>(tinted[j]), 0.95)
          << "seed " << seed << " object " << j << ": " << inside[j] << " of " << tinted[j];
      ++objects_checked;
    }
  }
  EXPECT_GE(objects_checked, 8u);
}

// Each object's label names what the annotators found, sits next to its
// box and is drawn in light text on a dark block.
TEST_F(OverlayOnGeneratedScenes, LabelsNameColourAndShapeAndAreDrawnBesideTheBox) {
  Engine engine(LoadPipeline(test::SourceDir() + "/pipelines/tabletop.yaml", *registry_), *registry_);
  const synth::RenderedFrame frame = synth::Render(synth::RandomScene(8));
  Cas cas = CasOf(frame, true);
  engine.Process(cas);
  const OverlayScene scene = OverlaySceneOf(cas);
  OverlayOptions no_labels;
  no_labels.labels = false;
  const Image with = DrawOverlay(scene), without = DrawOverlay(scene, no_labels);
  for (std::size_t j = 0; j < scene.objects.size(); ++j) {
    const auto& o = scene.objects[j];
    const auto& h = cas.hypotheses()[j];
    ASSERT_FALSE(o.label_lines.empty());
    const auto* colors = h.Find<ColorLabels>();
    const auto* shape = h.Find<ShapeLabel>();
    ASSERT_TRUE(colors && shape);
    EXPECT_NE(o.label_lines[0].find(std::string(EnumName(colors->colors.front()))), std::string::npos) << o.label_lines[0];
    EXPECT_NE(o.label_lines[0].find(std::string(EnumName(shape->shape))), std::string::npos) << o.label_lines[0];
    // Light text pixels within the label block: above the box or inside its top.
    int light = 0;
    for (int y = std::max(0, o.box.y - 20); y < std::min(480, o.box.y + 20); ++y) {
      for (int x = o.box.x; x < std::min(640, o.box.x + 120); ++x) {
        const Rgb a = At(with, y * 640 + x), b = At(without, y * 640 + x);
        light += a != b && a[0] > 200 && a[1] > 200 && a[2] > 200;
      }
    }
    EXPECT_GT(light, 30) << "object " << j << " label '" << o.label_lines[0] << "'";
  }
}

TEST(Overlay, SupportPlaneHullIsOutlinedWhereItsCornersProject) {
  const synth::RenderedFrame frame = synth::Render(synth::RandomScene(5));
  Cas cas = CasOf(frame, true);
  cas.intrinsics() = synth::KinectIntrinsics(640, 480);
  Plane table;
  table.role = PlaneRole::kSupport;
  table.hull = {{-0.2f, 0.1f, 1.0f}, {0.2f, 0.1f, 1.0f}, {0.2f, 0.1f, 1.5f}, {-0.2f, 0.1f, 1.5f}};
  cas.Annotate(table);
  Plane wall = table;
  wall.role = PlaneRole::kWall;
  cas.Annotate(wall);
  const OverlayScene scene = OverlaySceneOf(cas);
  ASSERT_EQ(scene.support_outlines.size(), 1u);  // the wall is not outlined
  ASSERT_EQ(scene.support_outlines[0].size(), 4u);
  EXPECT_NEAR(scene.support_outlines[0][0][0], 525 * -0.2 + 319.5, 1.0);
  EXPECT_NEAR(scene.support_outlines[0][0][1], 525 * 0.1 + 239.5, 1.0);
  OverlayOptions outline_only;
  outline_only.boxes = outline_only.labels = false;
  const Image drawn = DrawOverlay(scene, outline_only);
  // The midpoint of the near edge (y 0.1 at 1 m → row ≈ 292) changed colour.
  const int row = static_cast<int>(std::lround(525 * 0.1 + 239.5)), col = 320;
  EXPECT_NE(At(drawn, row * 640 + col), At(scene.background, row * 640 + col));
  EXPECT_EQ(At(drawn, 10 * 640 + 10), At(scene.background, 10 * 640 + 10));
}

// Without intrinsics the projection is read off the organized cloud's grid.
TEST(Overlay, ProjectionOfAnOrganizedCloudIsEstimatedFromItsGrid) {
  const synth::RenderedFrame frame = synth::Render(synth::RandomScene(2));
  const CameraIntrinsics k = synth::KinectIntrinsics(640, 480);
  const OverlayScene scene = OverlayBackgroundOf(CasOf(frame, false));
  ASSERT_TRUE(scene.projection.has_value());
  EXPECT_NEAR(scene.projection->fx, k.fx, 0.01 * k.fx);
  EXPECT_NEAR(scene.projection->fy, k.fy, 0.01 * k.fy);
  EXPECT_NEAR(scene.projection->cx, k.cx, 2.0);
  EXPECT_NEAR(scene.projection->cy, k.cy, 2.0);
  // Without a colour view the cloud's own colours are the picture.
  EXPECT_EQ(At(scene.background, 240 * 640 + 320), frame.cloud.colors()[240 * 640 + 320]);
}

// A colour view larger than the cloud is resampled to the cloud's grid, the
// grid hypotheses index.
TEST(Overlay, AColourViewOfAnotherSizeIsResampledToTheCloudGrid) {
  const synth::RenderedFrame small = synth::Render(synth::RandomScene(2, {}));
  Cas cas = CasOf(small, false);
  Image big(1280, 960, PixelFormat::kRgb8);
  std::fill_n(reinterpret_cast<Rgb*>(big.data()), 1280 * 960, Rgb{10, 200, 30});
  cas.color() = big;
  const OverlayScene scene = OverlayBackgroundOf(cas);
  EXPECT_EQ(scene.background.width(), small.cloud.width());
  EXPECT_EQ(scene.background.height(), small.cloud.height());
  EXPECT_EQ(At(scene.background, 1000), (Rgb{10, 200, 30}));
  EXPECT_EQ(scene.pixel_of_point[1000], 1000);
}

// An unorganized cloud is drawn through a virtual camera that frames it;
// each point's pixel is where that camera projects it.
TEST(Overlay, AnUnorganizedCloudIsRenderedThroughAVirtualCamera) {
  PointCloud cloud(2000, 1);
  for (int i = 0; i < 2000; ++i) {
    const float x = -0.5f + static_cast<float>(i % 50) * 0.02f, y = -0.3f + static_cast<float>(i / 50) * 0.015f;
    cloud.positions()[static_cast<std::size_t>(i)] = {x, y, 2.0f};
  }
  Cas cas;
  cas.cloud() = cloud;
  cas.AddHypothesis({0, 1, 2, 49}, Roi{});
  const OverlayScene scene = OverlaySceneOf(cas);
  ASSERT_EQ(scene.background.width(), 640);
  ASSERT_EQ(scene.background.height(), 480);
  ASSERT_TRUE(scene.projection.has_value());
  int inside = 0;
  for (int p : scene.pixel_of_point) inside += p >= 0;
  EXPECT_GE(inside, 1900);  // the 1-99 % range is framed, with a margin
  const auto& k = *scene.projection;
  const auto& p0 = cloud.positions()[1000];
  const int u = static_cast<int>(k.fx * p0.x() / p0.z() + k.cx), v = static_cast<int>(k.fy * p0.y() / p0.z() + k.cy);
  EXPECT_EQ(scene.pixel_of_point[1000], v * 640 + u);
  // The spread of x (1 m) and y (0.6 m) fills about 90 % of one side.
  const double spread_u = k.fx * 0.98 / 2.0, spread_v = k.fy * 0.585 / 2.0;
  EXPECT_GT(std::max(spread_u / 640, spread_v / 480), 0.8);
  ASSERT_EQ(scene.objects.size(), 1u);
  EXPECT_EQ(scene.objects[0].pixels.size(), 4u);
  EXPECT_GT(scene.objects[0].box.width, 100);  // points 0 and 49 are a row apart
}

TEST(Overlay, ColoursAreStablePerKeyAndDistinctBetweenKeys) {
  EXPECT_EQ(OverlayColor("obj-000000000001"), OverlayColor(std::string("obj-") + "000000000001"));
  std::set<Rgb> seen;
  for (int i = 0; i < 50; ++i) seen.insert(OverlayColor("obj-" + std::to_string(i)));
  EXPECT_GE(seen.size(), 49u);
  // Consecutive mask labels are far apart in colour.
  for (int k = 1; k < 30; ++k) {
    const Rgb a = IndexColor(k), b = IndexColor(k + 1);
    const int d = std::abs(a[0] - b[0]) + std::abs(a[1] - b[1]) + std::abs(a[2] - b[2]);
    EXPECT_GT(d, 90) << k;
  }
}

TEST(Overlay, MaskPreviewColoursEveryLabelAndLeavesBackgroundBlack) {
  Image mask(4, 2, PixelFormat::kMono16);
  auto* m = reinterpret_cast<std::uint16_t*>(mask.data());
  const std::uint16_t labels[8] = {0, 1, 1, 2, 0, 3, 3, 65535};
  std::copy(labels, labels + 8, m);
  const Image preview = MaskPreview(mask);
  ASSERT_EQ(preview.format(), PixelFormat::kRgb8);
  EXPECT_EQ(At(preview, 0), (Rgb{0, 0, 0}));
  EXPECT_EQ(At(preview, 1), IndexColor(1));
  EXPECT_EQ(At(preview, 1), At(preview, 2));
  EXPECT_NE(At(preview, 3), At(preview, 1));
  EXPECT_NE(At(preview, 7), (Rgb{0, 0, 0}));
}

// Flat objects (a dashed box) and the identity's tail in the label.
TEST(Overlay, FlatObjectsAreDashedAndIdentitiesGiveTheLabelAndColour) {
  Image color(200, 100, PixelFormat::kRgb8);
  std::fill_n(reinterpret_cast<Rgb*>(color.data()), 200 * 100, Rgb{90, 90, 90});
  PointCloud cloud(200, 100);
  for (auto& p : cloud.positions()) p = {0, 0, 1};
  Cas cas;
  cas.cloud() = cloud;
  cas.color() = color;
  std::vector<int> indices;
  for (int y = 40; y < 80; ++y) {
    for (int x = 50; x < 150; ++x) indices.push_back(y * 200 + x);
  }
  Hypothesis& h = cas.AddHypothesis(indices, Roi{50, 40, 100, 40});
  ShapeLabel flat;
  flat.shape = ShapeName::kFlat;
  cas.Annotate(h, flat);
  ObjectIdentity identity;
  identity.object_id = "obj-00000000beef";
  cas.Annotate(h, identity);
  const OverlayScene scene = OverlaySceneOf(cas);
  ASSERT_EQ(scene.objects.size(), 1u);
  const auto& o = scene.objects[0];
  EXPECT_TRUE(o.flat);
  EXPECT_EQ(o.key, "obj-00000000beef");
  EXPECT_EQ(o.label_lines[0].rfind("beef", 0), 0u) << o.label_lines[0];
  EXPECT_EQ(o.box, (Roi{50, 40, 100, 40}));
  OverlayOptions box_only;
  box_only.tint = 0;
  box_only.labels = false;
  const Image drawn = DrawOverlay(scene, box_only);
  // Along the bottom edge, dashes alternate with background.
  int on = 0, off = 0;
  for (int x = 52; x < 148; ++x) (At(drawn, 79 * 200 + x) == OverlayColor(o.key) ? on : off)++;
  EXPECT_GT(on, 40);
  EXPECT_GT(off, 20);
}

}  // namespace
}  // namespace percas
