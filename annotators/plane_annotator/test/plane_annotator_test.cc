#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "normal_estimator/normal_estimation.h"
#include "plane_annotator/plane_detection.h"
#include "percas/io/pcd_io.h"
#include "percas/testing/annotator_runner.h"
#include "percas/synth/scene_generator.h"
#include "support/test_support.h"

namespace percas::annotators {
namespace {

// The table top in the camera frame, oriented towards the camera.
Eigen::Vector4f TruthTablePlane(const synth::RenderedFrame& frame) {
  const Eigen::Isometry3d world_to_camera = frame.spec.camera_to_world.inverse();
  const Eigen::Vector3d n = world_to_camera.linear() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d p = world_to_camera * Eigen::Vector3d(frame.spec.table.center.x(),
                                                              frame.spec.table.center.y(), frame.spec.table.height);
  return Eigen::Vector4f(static_cast<float>(n.x()), static_cast<float>(n.y()), static_cast<float>(n.z()),
                         static_cast<float>(-n.dot(p)));
}

const DetectedPlane* Support(const std::vector<DetectedPlane>& planes) {
  for (const auto& p : planes) {
    if (p.role == PlaneRole::kSupport) return &p;
  }
  return nullptr;
}

synth::RenderedFrame Scene(std::uint64_t seed) {
  synth::GeneratorOptions options;
  options.width = 320;
  options.height = 240;
  return synth::Render(synth::RandomScene(seed, options));
}

TEST(PlaneDetection, FindsTheTableTopOnSyntheticScenesWithAndWithoutPose) {
  PlaneDetectionOptions options;
  options.min_inliers = 500;
  int with_pose = 0, without_pose = 0;
  const int scenes = 6;
  for (int s = 0; s < scenes; ++s) {
    synth::RenderedFrame frame = Scene(100 + static_cast<std::uint64_t>(s));
    EstimateNormals(frame.cloud, {});
    const Eigen::Vector4f truth = TruthTablePlane(frame);
    ASSERT_GT(truth[3], 0.f);
    for (bool use_pose : {true, false}) {
      const auto planes = DetectPlanes(frame.cloud, use_pose ? std::optional(frame.spec.camera_to_world) : std::nullopt,
                                       options);
      const DetectedPlane* support = Support(planes);
      ASSERT_NE(support, nullptr) << "scene " << s << (use_pose ? " with pose" : " without pose");
      const float angle = std::acos(std::min(1.f, support->coefficients.head<3>().dot(truth.head<3>())));
      const bool right = angle < 0.035f && std::abs(support->coefficients[3] - truth[3]) < 0.01f;
      (use_pose ? with_pose : without_pose) += right;
      EXPECT_GE(support->hull.size(), 4u);
    }
  }
  EXPECT_EQ(with_pose, scenes);  // within 2° and 1 cm of the true table top
  EXPECT_GE(without_pose, scenes - 1);
}

// The valid points of an organized frame, in raster order, as an
// unorganized cloud (what filtering or exporting tools write).
PointCloud Unorganized(const PointCloud& organized) {
  std::vector<Eigen::Vector3f> points;
  for (const auto& p : organized.positions()) {
    if (PointCloud::IsValid(p)) points.push_back(p);
  }
  PointCloud cloud(static_cast<int>(points.size()), 1);
  cloud.positions() = std::move(points);
  return cloud;
}

TEST(PlaneDetection, FindsTheTableTopOfUnorganizedClouds) {
  PlaneDetectionOptions options;
  options.min_inliers = 500;
  int right = 0;
  const int scenes = 4;
  for (int s = 0; s < scenes; ++s) {
    const synth::RenderedFrame frame = Scene(100 + static_cast<std::uint64_t>(s));
    PointCloud cloud = Unorganized(frame.cloud);
    ASSERT_FALSE(cloud.organized());
    EstimateNormals(cloud, {});
    const Eigen::Vector4f truth = TruthTablePlane(frame);
    for (bool use_pose : {true, false}) {
      const auto planes = DetectPlanes(cloud, use_pose ? std::optional(frame.spec.camera_to_world) : std::nullopt, options);
      const DetectedPlane* support = Support(planes);
      ASSERT_NE(support, nullptr) << "scene " << s << (use_pose ? " with pose" : " without pose");
      const float angle = std::acos(std::min(1.f, support->coefficients.head<3>().dot(truth.head<3>())));
      right += angle < 0.035f && std::abs(support->coefficients[3] - truth[3]) < 0.01f;
      EXPECT_GE(support->hull.size(), 4u);
    }
    // Seeded: the same cloud gives the same planes.
    const auto again = DetectPlanes(cloud, std::nullopt, options);
    const auto first = DetectPlanes(cloud, std::nullopt, options);
    ASSERT_EQ(again.size(), first.size());
    for (std::size_t k = 0; k < again.size(); ++k) EXPECT_EQ(again[k].inliers, first[k].inliers);
  }
  EXPECT_GE(right, 2 * scenes - 1);
}

// Visual odometry's world is often the first camera's optical frame (y
// down, not z up). The table must still be found, from the data: floor and
// table share one normal, which is up.
TEST(PlaneDetection, UpComesFromTheDataWhenThePosesWorldIsNotZUp) {
  PlaneDetectionOptions options;
  options.min_inliers = 500;
  int found = 0;
  for (std::uint64_t seed : {100u, 101u, 102u}) {
    synth::RenderedFrame frame = Scene(seed);
    EstimateNormals(frame.cloud, {});
    const Eigen::Vector4f truth = TruthTablePlane(frame);
    // The same world, expressed with y down: x right, y = -z_up, z = y_up.
    const Eigen::Isometry3d y_down(Eigen::AngleAxisd(-1.5707963267948966, Eigen::Vector3d::UnitX()));
    const Eigen::Isometry3d odometry_pose = y_down * frame.spec.camera_to_world;
    const auto planes = DetectPlanes(frame.cloud, odometry_pose, options);
    EXPECT_FALSE(PoseIsGravityAligned(planes, odometry_pose, options)) << "seed " << seed;
    EXPECT_TRUE(PoseIsGravityAligned(planes, frame.spec.camera_to_world, options)) << "seed " << seed;
    const DetectedPlane* support = Support(planes);
    ASSERT_NE(support, nullptr) << "seed " << seed;
    const float angle = std::acos(std::min(1.f, support->coefficients.head<3>().dot(truth.head<3>())));
    found += angle < 0.035f && std::abs(support->coefficients[3] - truth[3]) < 0.01f;
  }
  EXPECT_EQ(found, 3);
}

// A table and a sideboard at the same height 1 m apart are two planes, so
// the table's hull does not span the room; a table with a 15 cm gap
// (what an object occludes of it) stays one.
TEST(PlaneDetection, CoplanarSurfacesFarApartAreSeparatePlanes) {
  auto surface = [](std::vector<Eigen::Vector3f>& points, float x0, float x1, float z0, float z1) {
    for (float x = x0; x <= x1; x += 0.01f) {
      for (float z = z0; z <= z1; z += 0.01f) points.emplace_back(x, 0.5f, z);
    }
  };
  auto planes_of = [](std::vector<Eigen::Vector3f> points) {
    PointCloud cloud(static_cast<int>(points.size()), 1);
    cloud.positions() = std::move(points);
    cloud.EnableNormals().assign(cloud.size(), Eigen::Vector3f(0, -1, 0));
    PlaneDetectionOptions options;
    options.min_inliers = 500;
    return DetectPlanes(cloud, std::nullopt, options);
  };
  std::vector<Eigen::Vector3f> room;
  surface(room, -0.5f, 0.3f, 1.0f, 1.6f);  // the table
  surface(room, 1.3f, 1.7f, 1.0f, 1.3f);   // a sideboard 1 m to its right
  const auto apart = planes_of(room);
  ASSERT_EQ(apart.size(), 2u);
  EXPECT_EQ(apart[0].inliers.size(), 81u * 61u);
  EXPECT_EQ(apart[0].role, PlaneRole::kSupport);
  std::vector<Eigen::Vector3f> table;
  surface(table, -0.5f, 0.0f, 1.0f, 1.6f);
  surface(table, 0.15f, 0.5f, 1.0f, 1.6f);
  EXPECT_EQ(planes_of(table).size(), 1u);
}

TEST(PlaneAnnotator, WarnsWhenNoSupportPlaneIsFound) {
  // With the camera's z axis along world z (up), the plane 1 m in front
  // of it is a ceiling: level, but above the camera, so no support.
  Cas cas = test::MakeCas(test::MakePlaneCloud(80, 60, 1.f));
  cas.camera_to_world() = Eigen::Isometry3d::Identity();
  testing::AnnotatorRunner normals("NormalEstimator");
  testing::AnnotatorRunner planes("PlaneAnnotator", "{min_inliers: 500}");
  ASSERT_TRUE(normals.Process(cas).ok());
  ASSERT_TRUE(planes.Process(cas).ok());
  ASSERT_EQ(cas.warnings().size(), 1u);
  EXPECT_NE(cas.warnings()[0].message.find("no support plane among 1 planes"), std::string::npos)
      << cas.warnings()[0].message;
}

TEST(PlaneDetection, FloorIsNotTheSupportEvenWhenLarger) {
  PlaneDetectionOptions options;
  options.min_inliers = 500;
  synth::SceneSpec spec = synth::RandomScene(7, {320, 240, 2, 2, false});
  spec.table.size = Eigen::Vector2d(0.6, 0.5);  // a small table: the floor dominates the view
  synth::RenderedFrame frame = synth::Render(spec);
  EstimateNormals(frame.cloud, {});
  const auto planes = DetectPlanes(frame.cloud, frame.spec.camera_to_world, options);
  ASSERT_FALSE(planes.empty());
  const DetectedPlane* support = Support(planes);
  ASSERT_NE(support, nullptr);
  EXPECT_NEAR(support->coefficients[3], TruthTablePlane(frame)[3], 0.01f);
  const bool floor_found = std::any_of(planes.begin(), planes.end(), [](const DetectedPlane& p) {
    return p.role == PlaneRole::kFloor;
  });
  EXPECT_TRUE(floor_found);
}

// Poses put the world's origin where their maker chose: on the floor (the
// generator, a robot's map) or on the table. The support and the floor are
// the same planes whichever it is (with the origin on the table and world
// heights, the table was taken for the floor and the frame had no objects).
TEST(PlaneDetection, TheRolesDoNotDependOnWhereThePosesWorldHasItsOrigin) {
  PlaneDetectionOptions options;
  options.min_inliers = 500;
  synth::SceneSpec spec = synth::RandomScene(7, {320, 240, 2, 2, false});
  spec.table.size = Eigen::Vector2d(0.6, 0.5);  // the floor in view too
  synth::RenderedFrame frame = synth::Render(spec);
  EstimateNormals(frame.cloud, {});
  const Eigen::Vector4f truth = TruthTablePlane(frame);
  for (const double origin_height : {0.0, frame.spec.table.height, -3.0, 5.0}) {
    Eigen::Isometry3d pose = frame.spec.camera_to_world;
    pose.translation().z() -= origin_height;
    const auto planes = DetectPlanes(frame.cloud, pose, options);
    const DetectedPlane* support = Support(planes);
    ASSERT_NE(support, nullptr) << "origin " << origin_height << " m above the floor";
    EXPECT_NEAR(support->coefficients[3], truth[3], 0.01f) << origin_height;
    EXPECT_EQ(std::count_if(planes.begin(), planes.end(), [](const DetectedPlane& p) { return p.role == PlaneRole::kFloor; }),
              1)
        << origin_height;
  }
}

// Seed 11's scene with a table of `table_size` and nothing on it but blue
// cartons of `dimensions`, each at (towards the camera, across) metres from
// the table's centre; rendered at 320 × 240, with normals.
synth::RenderedFrame CartonsOnATable(const Eigen::Vector2d& table_size, const Eigen::Vector3d& dimensions,
                                     const std::vector<Eigen::Vector2d>& offsets) {
  synth::SceneSpec spec = synth::RandomScene(11, {320, 240, 0, 0, false});
  spec.table.size = table_size;
  const Eigen::Vector2d centre = spec.table.center;
  const Eigen::Vector2d eye = spec.camera_to_world.translation().head<2>();
  const Eigen::Vector2d towards = (eye - centre).normalized(), across(-towards.y(), towards.x());
  for (std::size_t n = 0; n < offsets.size(); ++n) {
    synth::ObjectSpec carton;
    carton.id = "o" + std::to_string(n);
    carton.shape = ShapeName::kBox;
    carton.color = ColorName::kBlue;
    carton.dimensions = dimensions;
    carton.position = centre + offsets[n].x() * towards + offsets[n].y() * across;
    spec.objects.push_back(carton);
  }
  synth::RenderedFrame frame = synth::Render(spec);
  EstimateNormals(frame.cloud, {});
  return frame;
}

// Without a pose the support is the nearest large level plane; three
// cartons of one height near the camera give one plane of their tops,
// nearer than the table and with over a quarter of the floor's points
// (seed 705 of the identity benchmark lost six frames' objects to it).
// Tops a few decimetres over a plane with twice their points are not it.
TEST(PlaneDetection, TheTopsOfCartonsOfOneHeightAreNotTheSupport) {
  PlaneDetectionOptions options;
  options.min_inliers = 500;
  const synth::RenderedFrame frame =
      CartonsOnATable({1.4, 1.0}, {0.3, 0.26, 0.25}, {{0.3, 0.3}, {0.3, -0.3}, {-0.05, 0}});
  const Eigen::Vector4f truth = TruthTablePlane(frame);
  const auto planes = DetectPlanes(frame.cloud, std::nullopt, options);
  ASSERT_FALSE(planes.empty());
  // The tops are a plane of their own, 25 cm nearer than the table, with
  // over a quarter of the largest plane's points: a support by size.
  const auto tops = std::find_if(planes.begin(), planes.end(), [&](const DetectedPlane& p) {
    return std::abs(p.coefficients[3] - (truth[3] - 0.25f)) < 0.02f;
  });
  ASSERT_NE(tops, planes.end());
  EXPECT_GE(4 * tops->inliers.size(), planes.front().inliers.size());
  EXPECT_NE(tops->role, PlaneRole::kSupport);
  const DetectedPlane* support = Support(planes);
  ASSERT_NE(support, nullptr);
  EXPECT_NEAR(support->coefficients[3], truth[3], 0.01f);
}

// Two large cartons near the camera: their tops hold more than half the
// points of the table they stand on, but their outline is under half of
// the table's. They are not the support, with a pose or without (seed
// 1004 of the identity benchmark lost two frames' objects to them).
TEST(PlaneDetection, TopsWithMoreThanHalfTheTablesPointsAreNotTheSupportEither) {
  PlaneDetectionOptions options;
  options.min_inliers = 500;
  const synth::RenderedFrame frame = CartonsOnATable({1.2, 0.9}, {0.34, 0.3, 0.22}, {{0.25, 0.22}, {0.25, -0.22}});
  const Eigen::Vector4f truth = TruthTablePlane(frame);
  for (const bool with_pose : {true, false}) {
    const auto planes =
        DetectPlanes(frame.cloud, with_pose ? std::optional(frame.spec.camera_to_world) : std::nullopt, options);
    const auto at_offset = [&](float offset) {
      return std::find_if(planes.begin(), planes.end(),
                          [&](const DetectedPlane& p) { return std::abs(p.coefficients[3] - offset) < 0.02f; });
    };
    const auto tops = at_offset(truth[3] - 0.22f), table = at_offset(truth[3]);
    ASSERT_NE(tops, planes.end());
    ASSERT_NE(table, planes.end());
    ASSERT_GE(2 * tops->inliers.size(), table->inliers.size()) << "the tops hold over half the table's points";
    EXPECT_NE(tops->role, PlaneRole::kSupport) << (with_pose ? "with pose" : "without pose");
    EXPECT_EQ(table->role, PlaneRole::kSupport) << (with_pose ? "with pose" : "without pose");
  }
}

TEST(PlaneAnnotator, AnnotatesPlanesThroughTheHarness) {
  synth::RenderedFrame frame = Scene(3);
  Cas cas = test::MakeCas(std::move(frame.cloud));
  cas.camera_to_world() = frame.spec.camera_to_world;
  testing::AnnotatorRunner normals("NormalEstimator");
  testing::AnnotatorRunner planes("PlaneAnnotator", "{min_inliers: 500}");
  ASSERT_TRUE(normals.Process(cas).ok());
  const Status status = planes.Process(cas);
  ASSERT_TRUE(status.ok()) << status.message();
  const auto found = cas.Select<Plane>();
  ASSERT_FALSE(found.empty());
  EXPECT_EQ(std::count_if(found.begin(), found.end(), [](const Plane* p) { return p->role == PlaneRole::kSupport; }), 1);
  EXPECT_EQ(cas.scene_annotations().front().annotator, "PlaneAnnotator");
}

TEST(PlaneAnnotator, WithoutNormalsItFailsWithAReason) {
  testing::AnnotatorRunner planes("PlaneAnnotator");
  Cas cas = test::MakeCas(test::MakePlaneCloud(20, 10, 1.f));
  EXPECT_EQ(planes.Process(cas).message(),
            "exception in Process: plane detection needs normals (run NormalEstimator first)");
}

TEST(PlaneDetectionReal, MugSceneTable) {
  PERCAS_REQUIRE_SHARED(path, "real/pcl/table_scene_mug_stereo_textured.pcd");
  PointCloud cloud = ReadPcd(path);
  EstimateNormals(cloud, {});
  const auto planes = DetectPlanes(cloud, std::nullopt, {});
  const DetectedPlane* support = Support(planes);
  ASSERT_NE(support, nullptr);
  EXPECT_GT(support->inliers.size(), 50000u);
  // The camera looks down at the table: its normal points up in the image (-y).
  EXPECT_LT(support->coefficients[1], -0.5f);
}

}  // namespace
}  // namespace percas::annotators
