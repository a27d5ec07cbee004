#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <numeric>
#include <numbers>
#include <nlohmann/json.hpp>

#include "percas/io/pcd_source.h"
#include "percas/io/rgbd_source.h"
#include "percas/synth/scene_generator.h"
#include "support/test_support.h"

namespace percas::synth {
namespace {

// A camera 1 m above the table top looking straight down at one red box.
SceneSpec TopDownScene(bool noise) {
  SceneSpec spec;
  spec.seed = 3;
  spec.intrinsics = KinectIntrinsics(160, 120);
  spec.table.height = 0.75;
  ObjectSpec box;
  box.id = "o0";
  box.shape = ShapeName::kBox;
  box.color = ColorName::kRed;
  box.dimensions = Eigen::Vector3d(0.2, 0.1, 0.12);
  box.position = Eigen::Vector2d(0.0, 0.0);
  spec.objects.push_back(box);
  // Optical z along world -z, x along world x.
  spec.camera_to_world.linear() << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  spec.camera_to_world.translation() = Eigen::Vector3d(0, 0, 1.75);
  spec.noise.enabled = noise;
  return spec;
}

TEST(SceneGenerator, GeometryAndGroundTruthAgree) {
  const RenderedFrame frame = Render(TopDownScene(false));
  const int w = 160;
  const auto& cloud = frame.cloud;
  // The centre pixel sees the box top: 1.75 - (0.75 + 0.12) = 0.88 m away.
  const std::size_t centre = 60 * w + 80;
  EXPECT_NEAR(cloud.positions()[centre].z(), 0.88, 0.0011);
  EXPECT_EQ(frame.labels.row<std::uint16_t>(60)[80], kFirstObjectLabel);
  EXPECT_EQ(frame.labels.row<std::uint16_t>(30)[30], kTableLabel);
  EXPECT_NEAR(cloud.positions()[30 * w + 30].z(), 1.0, 0.0011);  // the table top
  EXPECT_EQ(frame.labels.row<std::uint16_t>(2)[2], kFloorLabel);  // beyond the table's edge
  EXPECT_NEAR(cloud.positions()[2 * w + 2].z(), 1.75, 0.0011);
  EXPECT_EQ(cloud.colors()[centre][0] > 150, true);            // red, shaded
  EXPECT_LT(cloud.colors()[centre][1], 60);

  ASSERT_EQ(frame.objects.size(), 1u);
  const ObjectTruth& truth = frame.objects[0];
  EXPECT_NEAR(truth.box_volume_litres, 2.4, 1e-9);
  EXPECT_EQ(truth.size, SizeName::kMedium);
  EXPECT_TRUE(truth.center_camera.isApprox(Eigen::Vector3d(0, 0, 0.94), 1e-9));
  // Seen from above, only the top face: the visible centroid is on it.
  EXPECT_NEAR(truth.visible_centroid_camera.z(), 0.88, 0.002);
  // Top face 0.2 × 0.1 m at 0.88 m with f = 131.25 px: about 30 × 15 px.
  EXPECT_GT(truth.visible_points, 350);
  EXPECT_LT(truth.visible_points, 600);
}

TEST(SceneGenerator, NoiseGrowsWithDepthAndDropsPixels) {
  const RenderedFrame clean = Render(TopDownScene(false));
  const RenderedFrame noisy = Render(TopDownScene(true));
  EXPECT_LT(noisy.cloud.CountValid(), clean.cloud.CountValid());
  double sq = 0;
  int n = 0;
  for (std::size_t i = 0; i < clean.cloud.size(); ++i) {
    const auto& a = clean.cloud.positions()[i];
    const auto& b = noisy.cloud.positions()[i];
    if (!a.allFinite() || !b.allFinite() || std::abs(a.z() - 1.0f) > 0.01f) continue;  // table at 1 m
    sq += (a.z() - b.z()) * (a.z() - b.z());
    ++n;
  }
  const double sigma = std::sqrt(sq / n);
  // σ(1 m) = 0.0012 + 0.0019 · 0.36 ≈ 1.9 mm, plus 1 mm quantisation.
  EXPECT_GT(sigma, 0.0012);
  EXPECT_LT(sigma, 0.0035);
}

TEST(SceneGenerator, SameSeedSameScene) {
  GeneratorOptions options;
  options.width = 96;
  options.height = 72;
  const RenderedFrame a = Render(RandomScene(42, options));
  const RenderedFrame b = Render(RandomScene(42, options));
  const RenderedFrame c = Render(RandomScene(43, options));
  ASSERT_EQ(a.color.byte_size(), b.color.byte_size());
  EXPECT_EQ(std::memcmp(a.color.data(), b.color.data(), a.color.byte_size()), 0);
  EXPECT_EQ(std::memcmp(a.depth.data(), b.depth.data(), a.depth.byte_size()), 0);
  EXPECT_NE(std::memcmp(a.depth.data(), c.depth.data(), a.depth.byte_size()), 0);
  EXPECT_GE(a.objects.size(), 2u);
  EXPECT_LE(a.objects.size(), 6u);
}

TEST(SceneGenerator, WrittenFramesReadBackThroughBothSources) {
  const auto dir = test::TempDir("synth_write");
  GeneratorOptions options;
  options.width = 128;
  options.height = 96;
  for (int i = 0; i < 2; ++i) {
    WriteFrame(dir, "scene_" + std::to_string(i), Render(RandomScene(7 + static_cast<std::uint64_t>(i), options)));
  }
  PcdSource pcd({dir + "/pcd"});
  RgbdSource rgbd(dir + "/rgbd");
  ASSERT_EQ(pcd.size(), 2u);
  ASSERT_EQ(rgbd.size(), 2u);
  const Cas a = pcd.Read(1), b = rgbd.Read(1);
  ASSERT_TRUE(a.camera_to_world() && b.camera_to_world());
  EXPECT_TRUE(a.camera_to_world()->isApprox(*b.camera_to_world(), 1e-6));
  EXPECT_EQ(a.cloud()->CountValid(), b.cloud()->CountValid());
  // The PCD holds the renderer's float points; rgbd back-projects the mm depth.
  for (std::size_t i = 0; i < a.cloud()->size(); i += 97) {
    const auto& p = a.cloud()->positions()[i];
    if (p.allFinite()) {
      EXPECT_NEAR(p.z(), b.cloud()->positions()[i].z(), 1e-5);
    }
  }
  const auto truth = nlohmann::json::parse(test::ReadTextFile(dir + "/truth/scene_1.json"));
  EXPECT_EQ(truth["seed"], 8);
  EXPECT_GE(truth["objects"].size(), 2u);
  EXPECT_TRUE(truth["objects"][0]["visible_points"].is_number_integer());
}

}  // namespace
}  // namespace percas::synth

namespace percas::synth {
namespace {

// Distance of p (model frame) from the surface of a centred box of half extents h.
double BoxSurfaceDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& h) {
  const Eigen::Vector3d q = p.cwiseAbs() - h;
  if ((q.array() <= 0).all()) return -q.maxCoeff();             // inside: to the nearest face
  return q.cwiseMax(0.0).norm();                                  // outside
}

// What identity must survive: moves while the old place is out of view,
// objects put back, look-alike pairs, and the poses a robot reports.
TEST(SceneGenerator, SequencesMoveObjectsOutOfSightPutThemBackAndReportNoisyPoses) {
  SequenceOptions options;
  options.frames = 60;
  options.event_every = 4;
  options.max_objects = 14;
  options.pose_noise_mm = 5;
  options.pose_noise_deg = 0.3;
  int hidden_moves = 0, returns = 0, look_alikes = 0;
  std::vector<double> shift_mm, turn_deg;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    const Sequence sequence = RandomSequence(seed, options);
    ASSERT_EQ(sequence.frames.size(), 60u);
    ASSERT_EQ(sequence.reported_poses.size(), 60u);
    for (const auto& e : sequence.events) {
      hidden_moves += e.kind == "moved" && !e.place_in_view;
      if (e.kind == "returned") {
        ++returns;
        // The same object is back on the table from that frame on.
        const auto& objects = sequence.frames[static_cast<std::size_t>(e.frame)].objects;
        EXPECT_TRUE(std::any_of(objects.begin(), objects.end(), [&](const ObjectSpec& o) { return o.id == e.object; }));
      }
    }
    const auto& last = sequence.frames.back().objects;
    for (std::size_t i = 0; i < last.size(); ++i) {
      for (std::size_t j = i + 1; j < last.size(); ++j) {
        look_alikes += last[i].shape == last[j].shape && last[i].color == last[j].color &&
                       (last[i].dimensions - last[j].dimensions).norm() < 1e-9;
      }
    }
    for (std::size_t f = 0; f < sequence.frames.size(); ++f) {
      const Eigen::Isometry3d error = sequence.frames[f].camera_to_world.inverse() * *sequence.reported_poses[f];
      shift_mm.push_back(1000 * error.translation().norm());
      turn_deg.push_back(Eigen::AngleAxisd(error.linear()).angle() * 180 / std::numbers::pi);
    }
  }
  EXPECT_GE(hidden_moves, 4);
  EXPECT_GE(returns, 4);
  EXPECT_GE(look_alikes, 2);
  // Three axes of sigma 5 mm and 0.3 degrees: norms about 1.6 sigma on average.
  const auto mean = [](const std::vector<double>& v) { return std::accumulate(v.begin(), v.end(), 0.0) / v.size(); };
  EXPECT_NEAR(mean(shift_mm), 8.0, 2.0);
  EXPECT_NEAR(mean(turn_deg), 0.48, 0.12);
  // Without poses none are reported, and the scenes are the noisy run's.
  const Sequence noisy = RandomSequence(1, options);
  options.poses = false;
  const Sequence unposed = RandomSequence(1, options);
  for (const auto& pose : unposed.reported_poses) EXPECT_FALSE(pose.has_value());
  for (std::size_t f = 0; f < unposed.frames.size(); ++f) {
    ASSERT_EQ(unposed.frames[f].objects.size(), noisy.frames[f].objects.size()) << f;
    EXPECT_TRUE(unposed.frames[f].camera_to_world.isApprox(noisy.frames[f].camera_to_world)) << f;
    for (std::size_t k = 0; k < unposed.frames[f].objects.size(); ++k) {
      EXPECT_EQ(unposed.frames[f].objects[k].position, noisy.frames[f].objects[k].position);
    }
  }
}

// A place an object left while it was not in plain view may, for all the
// frames show, still hold it: an object of the same appearance is never
// put there until the camera has seen the place (seed 1102 put a carton's
// look-alike where the carton had stood before anyone saw it leave, and
// the look-alike took the carton's identity).
TEST(SceneGenerator, NoLookAlikeIsPutWhereAnObjectLeftUnseenBeforeThePlaceIsSeen) {
  SequenceOptions options;
  options.frames = 60;
  options.event_every = 3;
  options.initial_objects = 6;
  options.max_objects = 14;
  options.look_alike_share = 0.8;
  int places_left_unseen = 0, arrivals = 0;
  for (std::uint64_t seed = 1100; seed < 1112; ++seed) {
    const Sequence sequence = RandomSequence(seed, options);
    std::vector<ObjectSpec> unseen_left;
    for (std::size_t f = 1; f < sequence.frames.size(); ++f) {
      const SceneSpec& before = sequence.frames[f - 1];
      const SceneSpec& now = sequence.frames[f];
      const auto find = [](const SceneSpec& frame, const std::string& id) -> const ObjectSpec* {
        for (const auto& o : frame.objects) {
          if (o.id == id) return &o;
        }
        return nullptr;
      };
      for (const auto& o : now.objects) {
        const ObjectSpec* was = find(before, o.id);
        if (was && was->position == o.position) continue;
        ++arrivals;
        for (const auto& left : unseen_left) {
          EXPECT_FALSE(left.id != o.id && LookAlike(left, o) &&
                       (left.position - o.position).norm() < FootprintRadius(left) + FootprintRadius(o))
              << "seed " << seed << " frame " << f << ": " << o.id << " put where " << left.id << " left unseen";
        }
      }
      for (const auto& o : before.objects) {
        const ObjectSpec* is = find(now, o.id);
        if (!is || is->position != o.position) unseen_left.push_back(o);
      }
      std::erase_if(unseen_left, [&](const ObjectSpec& left) { return InPlainView(now, left); });
      places_left_unseen += static_cast<int>(unseen_left.size());
    }
  }
  EXPECT_GT(arrivals, 100);
  EXPECT_GT(places_left_unseen, 50);  // frames times places still unseen: the rule had work to do
}

TEST(ModelObjects, MeshesAreClosedAndFaceOutwards) {
  const TriangleMesh box = BoxMesh({0.2, 0.1, 0.05});
  EXPECT_NEAR(box.Area(), 2 * (0.2 * 0.1 + 0.2 * 0.05 + 0.1 * 0.05), 1e-12);
  const TriangleMesh cylinder = CylinderMesh(0.05, 0.1, 48);
  // 48 facets: the inscribed polygon's area and perimeter.
  const double side = 2 * 0.05 * std::sin(std::numbers::pi / 48);
  EXPECT_NEAR(cylinder.Area(), 48 * side * 0.1 + 2 * 48 * 0.5 * 0.05 * 0.05 * std::sin(2 * std::numbers::pi / 48), 1e-9);
  for (const TriangleMesh* m : {&box, &cylinder}) {
    // Outward: every face normal points away from the centre (signed volume > 0).
    double volume = 0;
    for (const Eigen::Vector3i& t : m->triangles) {
      volume += m->vertices[static_cast<std::size_t>(t[0])].dot(
                    m->vertices[static_cast<std::size_t>(t[1])].cross(m->vertices[static_cast<std::size_t>(t[2])])) / 6;
    }
    EXPECT_GT(volume, 0);
  }
}

TEST(ModelObjects, CanonicalFrameAlignsABoxWithItsEdges) {
  Eigen::Isometry3d tilted = Eigen::Isometry3d::Identity();
  tilted.linear() = (Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized())).toRotationMatrix();
  tilted.translation() = Eigen::Vector3d(0.3, -0.1, 0.2);
  const CatalogueModel model = Canonical("box", BoxMesh({0.06, 0.2, 0.13}, tilted));
  // x along the longest edge, z along the shortest, centred.
  const Eigen::AlignedBox3d b = model.mesh->Bounds();
  EXPECT_TRUE(b.sizes().isApprox(Eigen::Vector3d(0.2, 0.13, 0.06), 1e-9)) << b.sizes().transpose();
  EXPECT_LT(b.center().norm(), 1e-12);
}

TEST(ModelObjects, TruthPosesPutEveryVisiblePointOnTheModelSurface) {
  const std::vector<CatalogueModel> catalogue = {Canonical("box", BoxMesh({0.16, 0.09, 0.05}))};
  ModelSceneOptions options;
  options.width = 320;
  options.height = 240;
  options.min_models = options.max_models = 2;
  options.min_distractors = options.max_distractors = 2;
  int checked = 0, faces_down = 0;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    SceneSpec spec = RandomModelScene(seed, catalogue, options);
    spec.noise.enabled = false;
    const RenderedFrame frame = Render(spec);
    ASSERT_EQ(frame.models.size(), 2u);
    ASSERT_EQ(frame.objects.size(), spec.objects.size());
    for (const ModelTruth& m : frame.models) {
      EXPECT_EQ(m.label, kFirstObjectLabel + frame.objects.size() + static_cast<std::size_t>(&m - frame.models.data()));
      // It rests on the table: its lowest corner is at the table top.
      const double bottom = m.spec.model.mesh->Transformed(m.spec.model_to_world).Bounds().min().z();
      EXPECT_NEAR(bottom, spec.table.height, 1e-9);
      faces_down += std::abs((m.spec.model_to_world.linear() * Eigen::Vector3d::UnitZ()).z()) > 0.99;
      std::int64_t seen = 0;
      const auto* labels = reinterpret_cast<const std::uint16_t*>(frame.labels.data());
      for (std::size_t i = 0; i < frame.cloud.positions().size(); ++i) {
        if (labels[i] != m.label || !frame.cloud.positions()[i].allFinite()) continue;
        const Eigen::Vector3d p = m.model_to_camera.inverse() * frame.cloud.positions()[i].cast<double>();
        // Millimetre depth quantisation at up to ~1.5 m, seen at a slant.
        ASSERT_LT(BoxSurfaceDistance(p, Eigen::Vector3d(0.08, 0.045, 0.025)), 0.004) << "seed " << seed;
        ++seen;
      }
      EXPECT_EQ(seen, m.visible_points);
      EXPECT_LE(m.visible_points, m.silhouette_pixels);
      checked += m.visible_points > 0;
    }
    const nlohmann::json truth = nlohmann::json::parse(TruthJson(frame));
    ASSERT_EQ(truth["models"].size(), 2u);
    EXPECT_EQ(truth["models"][0]["model"], "box");
    EXPECT_EQ(truth["models"][1]["visible_points"], frame.models[1].visible_points);
  }
  EXPECT_GE(checked, 10);
  EXPECT_GE(faces_down, 1);  // resting on its big face (±z) happens
}

TEST(ModelObjects, WorkpiecesAreCompoundsOfTheirParts) {
  const std::vector<CatalogueModel> w = Workpieces();
  ASSERT_EQ(w.size(), 3u);
  EXPECT_EQ(w[0].name, "l_bracket");
  EXPECT_EQ(w[1].name, "flanged_shaft");
  EXPECT_EQ(w[2].name, "boss_block");
  // The L-bracket in its canonical frame: 16 × 12 × 8 cm, edges along the axes.
  EXPECT_TRUE(w[0].mesh->Bounds().sizes().isApprox(Eigen::Vector3d(0.16, 0.12, 0.08), 1e-9)) << w[0].mesh->Bounds().sizes().transpose();
  EXPECT_EQ(w[1].mesh->triangles.size(), 2u * 4 * 48);
  // It stands on its flange (or lies on a plate), never on the shaft's end
  // nor the boss's top: too small to stand on.
  const std::vector<double> shaft = RestingFaces(w[1]);  // x along the shaft: the flange at one end
  EXPECT_EQ(std::count_if(shaft.begin(), shaft.end(), [](double a) { return a > 0; }), 1);
  EXPECT_NEAR(*std::max_element(shaft.begin(), shaft.end()), 48 * 0.5 * 0.06 * 0.06 * std::sin(2 * std::numbers::pi / 48), 1e-9);
  const std::vector<double> block = RestingFaces(w[2]);
  EXPECT_EQ(std::count_if(block.begin(), block.end(), [](double a) { return a > 0; }), 5);
  const std::vector<double> box = RestingFaces(Canonical("box", BoxMesh({0.2, 0.1, 0.05})));
  EXPECT_NEAR(box[4], 0.2 * 0.1, 1e-12);
  EXPECT_NEAR(box[1], 0.1 * 0.05, 1e-12);
}

}  // namespace
}  // namespace percas::synth

namespace percas::synth {
namespace {

double PointTriangleDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  // Closest point by projecting onto the plane, else onto the edges.
  const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
  const Eigen::Vector3d q = p - n.dot(p - a) * n;
  const auto inside = [&](const Eigen::Vector3d& u, const Eigen::Vector3d& v) { return (v - u).cross(q - u).dot(n) >= 0; };
  if (inside(a, b) && inside(b, c) && inside(c, a)) return (p - q).norm();
  const auto segment = [&](const Eigen::Vector3d& u, const Eigen::Vector3d& v) {
    const double t = std::clamp((p - u).dot(v - u) / (v - u).squaredNorm(), 0.0, 1.0);
    return (p - (u + t * (v - u))).norm();
  };
  return std::min({segment(a, b), segment(b, c), segment(c, a)});
}

TEST(ModelObjects, WorkpieceTruthPosesPutVisiblePointsOnTheirMeshes) {
  ModelSceneOptions options;
  options.width = 320;
  options.height = 240;
  options.min_models = options.max_models = 3;
  int checked = 0;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    SceneSpec spec = RandomModelScene(seed, Workpieces(), options);
    spec.noise.enabled = false;
    const RenderedFrame frame = Render(spec);
    const auto* labels = reinterpret_cast<const std::uint16_t*>(frame.labels.data());
    for (const ModelTruth& m : frame.models) {
      const TriangleMesh& mesh = *m.spec.model.mesh;
      const Eigen::Isometry3d to_model = m.model_to_camera.inverse();
      int n = 0;
      for (std::size_t i = 0; i < frame.cloud.positions().size(); i += 7) {
        if (labels[i] != m.label || !frame.cloud.positions()[i].allFinite()) continue;
        const Eigen::Vector3d p = to_model * frame.cloud.positions()[i].cast<double>();
        double best = 1e9;
        for (const Eigen::Vector3i& t : mesh.triangles) {
          best = std::min(best, PointTriangleDistance(p, mesh.vertices[static_cast<std::size_t>(t[0])],
                                                      mesh.vertices[static_cast<std::size_t>(t[1])],
                                                      mesh.vertices[static_cast<std::size_t>(t[2])]));
        }
        ASSERT_LT(best, 0.004) << m.spec.model.name << " seed " << seed;
        ++n;
      }
      checked += n > 10;
    }
  }
  EXPECT_GE(checked, 8);
}

}  // namespace
}  // namespace percas::synth
