#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>

#include "psorr/oriented_box.h"
#include "psorr/primitive_decomposition.h"
#include "psorr/model_io.h"
#include "psorr/recognition.h"
#include "percas/error.h"
#include "percas/io/file_limits.h"
#include "percas/io/pcd_io.h"
#include "percas/engine.h"
#include "percas/pipeline/pipeline_loader.h"
#include "percas/registry.h"
#include "percas/typesystem/model_recognition.h"
#include "percas/synth/scene_generator.h"
#include "support/test_support.h"

namespace percas::annotators::psorr {
namespace {

struct OrientedPoints {
  std::vector<Eigen::Vector3d> points, normals;
  void Add(const Eigen::Vector3d& p, const Eigen::Vector3d& n) {
    points.push_back(p);
    normals.push_back(n.normalized());
  }
};

// Points every `step` metres on the faces of a box of `size` centred at
// the origin, with outward normals; `faces` selects them (bit k: face k of
// +x, -x, +y, -y, +z, -z).
OrientedPoints BoxSurface(const Eigen::Vector3d& size, double step, int faces = 0x3f) {
  OrientedPoints out;
  const Eigen::Vector3d h = size / 2;
  for (int axis = 0; axis < 3; ++axis) {
    for (int sign = 0; sign < 2; ++sign) {
      if (!(faces & (1 << (2 * axis + sign)))) continue;
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      Eigen::Vector3d n = Eigen::Vector3d::Zero();
      n[axis] = sign == 0 ? 1 : -1;
      // Inset by half a step so that edges belong to one face.
      for (double a = -h[u] + step / 2; a < h[u]; a += step) {
        for (double b = -h[v] + step / 2; b < h[v]; b += step) {
          Eigen::Vector3d p;
          p[axis] = n[axis] * h[axis];
          p[u] = a;
          p[v] = b;
          out.Add(p, n);
        }
      }
    }
  }
  return out;
}

std::vector<Eigen::Vector3d> SortedNormals(const PrimitiveGraph& g) {
  std::vector<Eigen::Vector3d> normals;
  for (const auto& p : g.primitives) normals.push_back(p.normal);
  std::sort(normals.begin(), normals.end(), [](const auto& a, const auto& b) {
    return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
  });
  return normals;
}

TEST(Decompose, ABoxGivesSixPlanesWithItsFaceNormals) {
  const OrientedPoints box = BoxSurface({0.2, 0.12, 0.3}, 0.005);
  const PrimitiveGraph g = Decompose(box.points, box.normals);
  ASSERT_EQ(g.primitives.size(), 6u);
  std::vector<Eigen::Vector3d> expected = {{-1, 0, 0}, {0, -1, 0}, {0, 0, -1}, {0, 0, 1}, {0, 1, 0}, {1, 0, 0}};
  const auto normals = SortedNormals(g);
  for (std::size_t k = 0; k < 6; ++k) {
    EXPECT_GT(normals[k].dot(expected[k]), std::cos(2.0 * std::numbers::pi / 180)) << k << ": " << normals[k].transpose();
  }
  std::size_t explained = 0;
  for (const auto& p : g.primitives) {
    EXPECT_EQ(p.kind, PrimitiveKind::kPlane);
    explained += p.inliers.size();
  }
  EXPECT_GE(explained, box.points.size() * 97 / 100);
  // Each face touches four others: 12 edges, one per box edge.
  EXPECT_EQ(g.adjacency.size(), 12u);
}

TEST(Decompose, ABoxSeenFromOneSideGivesThreePlanes) {
  const OrientedPoints seen = BoxSurface({0.2, 0.12, 0.3}, 0.005, 0b010101);  // +x, +y, +z
  const PrimitiveGraph g = Decompose(seen.points, seen.normals);
  ASSERT_EQ(g.primitives.size(), 3u);
  const auto normals = SortedNormals(g);
  EXPECT_GT(normals[0].z(), 0.999);
  EXPECT_GT(normals[1].y(), 0.999);
  EXPECT_GT(normals[2].x(), 0.999);
  // The +z face's box: 0.2 × 0.12, flat, at z = 0.15.
  for (const auto& p : g.primitives) {
    if (p.normal.z() < 0.9) continue;
    std::vector<double> sides = {2 * p.box.half_extent[0], 2 * p.box.half_extent[1]};
    std::sort(sides.begin(), sides.end());
    EXPECT_NEAR(sides[0], 0.115, 0.006);
    EXPECT_NEAR(sides[1], 0.195, 0.006);
    EXPECT_NEAR(p.box.center.z(), 0.15, 1e-6);
  }
}

TEST(Decompose, ACylindersAxisAndRadiusAreRecovered) {
  OrientedPoints cylinder;
  const Eigen::Vector3d axis = Eigen::Vector3d(0.2, -0.1, 1).normalized();
  const Eigen::Vector3d u = axis.unitOrthogonal(), v = axis.cross(u), base(0.3, 0.1, 0.9);
  const double r = 0.04;
  for (double t = 0; t < 0.15; t += 0.004) {
    for (double a = 0; a < 2 * std::numbers::pi; a += 0.1) {
      const Eigen::Vector3d radial = std::cos(a) * u + std::sin(a) * v;
      cylinder.Add(base + t * axis + r * radial, radial);
    }
  }
  const PrimitiveGraph g = Decompose(cylinder.points, cylinder.normals);
  ASSERT_GE(g.primitives.size(), 1u);
  const Primitive& p = g.primitives.front();
  ASSERT_EQ(p.kind, PrimitiveKind::kCylinder);
  EXPECT_GT(std::abs(p.axis.dot(axis)), std::cos(3.0 * std::numbers::pi / 180));
  EXPECT_NEAR(p.radius, r, 0.003);
  EXPECT_GE(p.inliers.size(), cylinder.points.size() * 9 / 10);
  EXPECT_NEAR(2 * p.box.half_extent.z(), 0.148, 0.006);
}

TEST(Decompose, MdlMergingJoinsTwoHalvesOfOnePlane) {
  // One plane with a 5 cm gap down its middle: two patches, one model.
  OrientedPoints halves;
  for (double x = -0.2; x <= 0.2; x += 0.005) {
    if (std::abs(x) < 0.025) continue;
    for (double y = -0.1; y <= 0.1; y += 0.005) halves.Add({x, y, 0.8}, {0, 0, 1});
  }
  DecomposeOptions no_merge;
  no_merge.merge = false;
  EXPECT_EQ(Decompose(halves.points, halves.normals, no_merge).primitives.size(), 2u);
  const PrimitiveGraph merged = Decompose(halves.points, halves.normals);
  ASSERT_EQ(merged.primitives.size(), 1u);
  EXPECT_EQ(merged.primitives[0].inliers.size(), halves.points.size());
  EXPECT_NEAR(std::abs(merged.primitives[0].d), 0.8, 1e-9);
  // Two parallel planes 3 cm apart are not one plane.
  OrientedPoints steps = halves;
  for (auto& p : steps.points) {
    if (p.x() > 0) p.z() += 0.03;
  }
  EXPECT_EQ(Decompose(steps.points, steps.normals).primitives.size(), 2u);
}

OrientedBox3 AxisAligned(const Eigen::Vector3d& center, const Eigen::Vector3d& size) {
  OrientedBox3 b;
  b.center = center;
  b.half_extent = size / 2;
  return b;
}

TEST(IntersectionVolume, KnownBoxesAreExact) {
  const OrientedBox3 unit = AxisAligned({0, 0, 0}, {1, 1, 1});
  EXPECT_NEAR(IntersectionVolume(unit, AxisAligned({0.5, 0, 0}, {1, 1, 1})), 0.5, 1e-12);
  EXPECT_NEAR(IntersectionVolume(unit, AxisAligned({0.5, 0.5, 0.5}, {1, 1, 1})), 0.125, 1e-12);
  EXPECT_EQ(IntersectionVolume(unit, AxisAligned({2, 0, 0}, {1, 1, 1})), 0.0);
  EXPECT_NEAR(IntersectionVolume(unit, AxisAligned({0.1, 0, 0}, {0.2, 0.3, 0.4})), 0.024, 1e-12);  // contained
  // Turned by 45° about z: a regular octagon of area 2(√2 − 1), 1 high.
  OrientedBox3 turned = unit;
  turned.axes = Eigen::AngleAxisd(std::numbers::pi / 4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_NEAR(IntersectionVolume(unit, turned), 2 * (std::sqrt(2.0) - 1), 1e-12);
  EXPECT_NEAR(IntersectionVolume(turned, unit), 2 * (std::sqrt(2.0) - 1), 1e-12);
  EXPECT_NEAR(IntersectionVolume(turned, turned), 1.0, 1e-12);
}

// Random boxes: the clipped volume is symmetric and agrees with counting
// grid points inside both.
TEST(IntersectionVolume, AgreesWithCountingForTurnedBoxes) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uni(-1, 1);
  for (int trial = 0; trial < 10; ++trial) {
    OrientedBox3 a, b;
    for (OrientedBox3* box : {&a, &b}) {
      box->center = 0.15 * Eigen::Vector3d(uni(rng), uni(rng), uni(rng));
      box->half_extent = Eigen::Vector3d(0.1 + 0.1 * std::abs(uni(rng)), 0.1 + 0.1 * std::abs(uni(rng)), 0.1 + 0.1 * std::abs(uni(rng)));
      box->axes = Eigen::Quaterniond(uni(rng), uni(rng), uni(rng), uni(rng)).normalized().toRotationMatrix();
    }
    const auto inside = [](const OrientedBox3& box, const Eigen::Vector3d& p) {
      return ((box.axes.transpose() * (p - box.center)).cwiseAbs() - box.half_extent).maxCoeff() <= 0;
    };
    const double step = 0.006;
    double counted = 0;
    for (double x = -0.5; x < 0.5; x += step) {
      for (double y = -0.5; y < 0.5; y += step) {
        for (double z = -0.5; z < 0.5; z += step) {
          const Eigen::Vector3d p(x, y, z);
          counted += inside(a, p) && inside(b, p);
        }
      }
    }
    counted *= step * step * step;
    const double clipped = IntersectionVolume(a, b);
    EXPECT_NEAR(clipped, IntersectionVolume(b, a), 1e-12);
    EXPECT_NEAR(clipped, counted, 0.03 * std::max(counted, 1e-3)) << trial;
  }
}

OrientedPoints Moved(const OrientedPoints& in, const Eigen::Isometry3d& pose) {
  OrientedPoints out;
  for (std::size_t i = 0; i < in.points.size(); ++i) out.Add(pose * in.points[i], pose.linear() * in.normals[i]);
  return out;
}

// Largest distance from a corner of the box moved by `a` to the nearest
// corner of it moved by `b`: 0 for poses equal up to the box's symmetries.
double CornerError(const Eigen::Vector3d& size, const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  OrientedBox3 box;
  box.half_extent = size / 2;
  double worst = 0;
  for (const auto& ca : box.Corners()) {
    double nearest = 1e9;
    for (const auto& cb : box.Corners()) nearest = std::min(nearest, (a * ca - b * cb).norm());
    worst = std::max(worst, nearest);
  }
  return worst;
}

TEST(Recognize, AKnownModelIsFoundAtItsPoseFromAPartialView) {
  const Eigen::Vector3d size(0.2, 0.12, 0.3), other_size(0.1, 0.1, 0.1);
  ModelLibrary library;
  const OrientedPoints model = BoxSurface(size, 0.005);
  const OrientedPoints cube = BoxSurface(other_size, 0.005);
  library.Add("cube", cube.points, cube.normals);
  library.Add("box", model.points, model.normals);
  ASSERT_EQ(library.models()[1].graph.primitives.size(), 6u);
  EXPECT_GT(library.pair_count(), 10000u);

  Eigen::Isometry3d truth = Eigen::Isometry3d::Identity();
  truth.rotate(Eigen::AngleAxisd(0.6, Eigen::Vector3d(1, 2, 0.5).normalized()));
  truth.translation() = Eigen::Vector3d(0.1, -0.2, 0.9);
  // Three faces, as a camera sees a box, from a denser scan than the model's.
  const OrientedPoints seen = Moved(BoxSurface(size, 0.004, 0b010101), truth);
  const PrimitiveGraph scene = Decompose(seen.points, seen.normals);
  ASSERT_EQ(scene.primitives.size(), 3u);
  RecognitionStats stats;
  const auto found = Recognize(scene, library, &stats);
  ASSERT_GE(found.size(), 1u);
  EXPECT_EQ(found[0].name, "box");
  EXPECT_GT(found[0].score, 0.3);
  EXPECT_LT(CornerError(size, found[0].pose, truth), 0.005);
  EXPECT_GT(stats.hypotheses, 0u);
  // A pose equal up to symmetry is a rotation by 0 or 180° about a box axis.
  const Eigen::Matrix3d relative = truth.linear().transpose() * found[0].pose.linear();
  EXPECT_NEAR(std::abs(relative.trace()), relative.trace() > 2 ? 3.0 : 1.0, 0.01);
}

// The side and caps of a cylinder along z, centred at `center`, radius r, height h.
OrientedPoints CylinderSurface(double r, double h, const Eigen::Vector3d& center, double step, bool bottom = true) {
  OrientedPoints out;
  const int around = static_cast<int>(2 * std::numbers::pi * r / step);
  for (int k = 0; k < around; ++k) {
    const double a = 2 * std::numbers::pi * k / around;
    const Eigen::Vector3d radial(std::cos(a), std::sin(a), 0);
    for (double z = -h / 2 + step / 2; z < h / 2; z += step) out.Add(center + r * radial + Eigen::Vector3d(0, 0, z), radial);
  }
  for (double x = -r; x <= r; x += step) {
    for (double y = -r; y <= r; y += step) {
      if (x * x + y * y > r * r) continue;
      out.Add(center + Eigen::Vector3d(x, y, h / 2), Eigen::Vector3d::UnitZ());
      if (bottom) out.Add(center + Eigen::Vector3d(x, y, -h / 2), -Eigen::Vector3d::UnitZ());
    }
  }
  return out;
}

// Only the points whose normals face a sensor at the origin.
OrientedPoints Facing(const OrientedPoints& in) {
  OrientedPoints out;
  for (std::size_t i = 0; i < in.points.size(); ++i) {
    if (in.normals[i].dot(in.points[i]) < -0.2 * in.points[i].norm()) out.Add(in.points[i], in.normals[i]);
  }
  return out;
}

TEST(Recognize, ACanIsFoundFromItsSideAndTopByItsCylinder) {
  ModelLibrary library;
  const OrientedPoints can = CylinderSurface(0.04, 0.14, Eigen::Vector3d::Zero(), 0.004);
  library.Add("can", can.points, can.normals);
  const OrientedPoints box = BoxSurface({0.1, 0.08, 0.14}, 0.005);
  library.Add("box", box.points, box.normals);
  // Standing upright 0.8 m in front of the sensor, seen from above at 40°.
  Eigen::Isometry3d truth = Eigen::Isometry3d::Identity();
  truth.rotate(Eigen::AngleAxisd(-0.7 - std::numbers::pi / 2, Eigen::Vector3d::UnitX()));
  truth.translation() = Eigen::Vector3d(0.05, 0.02, 0.8);
  const OrientedPoints seen = Facing(Moved(CylinderSurface(0.04, 0.14, Eigen::Vector3d::Zero(), 0.003), truth));
  const PrimitiveGraph scene = Decompose(seen.points, seen.normals);
  int cylinders = 0;
  for (const auto& p : scene.primitives) cylinders += p.kind == PrimitiveKind::kCylinder;
  ASSERT_GE(cylinders, 1);
  RecognitionStats stats;
  const auto found = Recognize(scene, library, &stats, &seen.points);
  ASSERT_GE(found.size(), 1u);
  EXPECT_EQ(found[0].name, "can");
  EXPECT_GT(stats.cylinder_hypotheses, 0u);
  // The axis and the centre; the turn about the axis is free.
  const Eigen::Vector3d axis = found[0].pose.linear() * Eigen::Vector3d::UnitZ();
  EXPECT_GT(std::abs(axis.dot(truth.linear() * Eigen::Vector3d::UnitZ())), std::cos(3 * std::numbers::pi / 180));
  EXPECT_LT((found[0].pose.translation() - truth.translation()).norm(), 0.005);
}

TEST(Recognize, FreeSpaceRulesOutAPoseThatPutsABossWhereTheSensorSawThrough) {
  // A block 14 × 10 × 6 cm with a boss on top, and the same block plain.
  const Eigen::Vector3d size(0.14, 0.10, 0.06);
  OrientedPoints boss_block = BoxSurface(size, 0.005);
  const OrientedPoints boss = CylinderSurface(0.025, 0.04, Eigen::Vector3d(0.03, 0, 0.05), 0.004, false);
  for (std::size_t i = 0; i < boss.points.size(); ++i) boss_block.Add(boss.points[i], boss.normals[i]);
  ModelLibrary library;
  library.Add("boss_block", boss_block.points, boss_block.normals);
  ModelLibrary both;
  both.Add("boss_block", boss_block.points, boss_block.normals);
  const OrientedPoints plain = BoxSurface(size, 0.005);
  both.Add("block", plain.points, plain.normals);

  // A plain block seen on its top and two sides, a wall 0.5 m behind it.
  Eigen::Isometry3d truth = Eigen::Isometry3d::Identity();
  truth.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d(1, 1, 1.5).normalized(), -Eigen::Vector3d::UnitZ()).toRotationMatrix();
  truth.translation() = Eigen::Vector3d(0, 0, 0.8);
  const OrientedPoints seen = Facing(Moved(BoxSurface(size, 0.004), truth));
  std::vector<Eigen::Vector3d> view = seen.points;
  for (double x = -0.6; x <= 0.6; x += 0.004) {
    for (double y = -0.6; y <= 0.6; y += 0.004) view.emplace_back(x, y, 1.3);
  }
  const SensorView sensor(view);
  const PrimitiveGraph scene = Decompose(seen.points, seen.normals);
  ASSERT_EQ(scene.primitives.size(), 3u);

  // Where a pose puts the boss: facing the sensor (where it saw the top
  // face and the wall instead) or turned away, hidden under the block.
  const auto boss_faces_sensor = [](const Recognition& r) {
    const Eigen::Vector3d top = r.pose * Eigen::Vector3d(0.03, 0, 0.07);
    return (r.pose.linear() * Eigen::Vector3d::UnitZ()).dot(top) < 0;
  };
  // Without the view the block's faces fit the boss block's with the boss
  // on the seen top face as well as under it: the first is what wins.
  const auto blind = Recognize(scene, library, nullptr, &seen.points);
  ASSERT_GE(blind.size(), 1u);
  EXPECT_EQ(blind[0].name, "boss_block");
  EXPECT_TRUE(boss_faces_sensor(blind[0]));
  // With it, only the boss turned away is left, and the plain block beats that.
  for (const Recognition& r : Recognize(scene, library, nullptr, &seen.points, &sensor)) EXPECT_FALSE(boss_faces_sensor(r));
  const auto found = Recognize(scene, both, nullptr, &seen.points, &sensor);
  ASSERT_GE(found.size(), 1u);
  EXPECT_EQ(found[0].name, "block");
  EXPECT_LT(CornerError(size, found[0].pose, truth), 0.005);
}

TEST(SensorView, GivesTheNearestDepthAroundARay) {
  const SensorView view(std::vector<Eigen::Vector3d>{{0, 0, 1.0}, {0.0005, 0, 0.5}, {0.2, 0.1, 2.0}, {-0.2, -0.1, 3.0}}, 0.004);
  EXPECT_DOUBLE_EQ(view.Nearest({0, 0, 0.7}), 0.5);        // the nearer of the two on that ray
  EXPECT_DOUBLE_EQ(view.Nearest({0.1, 0.05, 1.0}), 2.0);   // the same direction as (0.2, 0.1, 2)
  EXPECT_DOUBLE_EQ(view.Nearest({0.0, 0.05, 1.0}), 0.0);   // nothing measured there
  EXPECT_DOUBLE_EQ(view.Nearest({0.0, 0.0, -1.0}), 0.0);   // behind the sensor
  // A cloud's float positions, pixels without depth (NaN) among them.
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const SensorView cloud(std::vector<Eigen::Vector3f>{{0, 0, 1.0f}, {nan, nan, nan}, {0.0005f, 0, 0.5f}}, 0.004);
  EXPECT_NEAR(cloud.Nearest({0, 0, 0.7}), 0.5, 1e-7);
}

// A box as an OBJ mesh: 8 vertices, 6 quads wound counter-clockwise from outside.
std::string BoxObj(const Eigen::Vector3d& size) {
  std::string obj = "# box\n";
  for (int i = 0; i < 8; ++i) {
    obj += "v " + std::to_string((i & 1 ? 0.5 : -0.5) * size.x()) + " " + std::to_string((i & 2 ? 0.5 : -0.5) * size.y()) +
           " " + std::to_string((i & 4 ? 0.5 : -0.5) * size.z()) + "\n";
  }
  obj += "f 1 5 7 3\nf 2 4 8 6\nf 1 2 6 5\nf 3 7 8 4\nf 1 3 4 2\nf 5 6 8 7\n";
  return obj;
}

TEST(ModelFiles, AMeshIsSampledWithOutwardNormalsAndALibraryRoundTrips) {
  const std::string dir = test::TempDir("psorr_models");
  const Eigen::Vector3d size(0.2, 0.12, 0.3);
  test::WriteTextFile(dir + "/box.obj", BoxObj(size));
  const OrientedPointSet box = LoadModelFile(dir + "/box.obj", 0.004);
  ASSERT_GT(box.points.size(), 5000u);
  for (std::size_t i = 0; i < box.points.size(); i += 97) {
    EXPECT_GT(box.normals[i].dot(box.points[i]), 0) << "normal " << i << " points inwards";
    EXPECT_NEAR((box.points[i].cwiseAbs() - size / 2).maxCoeff(), 0, 1e-9);
  }
  test::WriteTextFile(dir + "/cube.obj", BoxObj({0.1, 0.1, 0.1}));
  SaveLibrary(dir + "/lib.psorr", {{"box", box}, {"cube", LoadModelFile(dir + "/cube.obj", 0.004)}});
  const auto models = LoadLibraryModels(dir + "/lib.psorr");
  ASSERT_EQ(models.size(), 2u);
  EXPECT_EQ(models[0].first, "box");
  ASSERT_EQ(models[0].second.points.size(), box.points.size());
  EXPECT_NEAR((models[0].second.points[10] - box.points[10]).norm(), 0, 1e-6);  // stored as float32

  // The library file recognises the box in a partial view.
  const ModelLibrary library = LoadLibrary(dir + "/lib.psorr");
  Eigen::Isometry3d truth = Eigen::Isometry3d::Identity();
  truth.rotate(Eigen::AngleAxisd(-0.4, Eigen::Vector3d(0.3, 1, 0.2).normalized()));
  truth.translation() = Eigen::Vector3d(-0.1, 0.05, 1.1);
  const OrientedPoints seen = Moved(BoxSurface(size, 0.004, 0b101001), truth);  // -x, -y, +z
  const auto found = Recognize(Decompose(seen.points, seen.normals), library);
  ASSERT_FALSE(found.empty());
  EXPECT_EQ(found[0].name, "box");
  EXPECT_LT(CornerError(size, found[0].pose, truth), 0.005);
}

TEST(ModelFiles, BadFilesAreNamed) {
  const std::string dir = test::TempDir("psorr_bad");
  test::WriteTextFile(dir + "/bad.obj", "v 0 0 0\nv 1 0 0\nf 1 2 9\n");
  try {
    LoadModelFile(dir + "/bad.obj");
    FAIL() << "a face of a missing vertex loaded";
  } catch (const IoError& e) {
    EXPECT_EQ(std::string(e.what()), dir + "/bad.obj:3: face vertex '9' does not exist");
  }
  EXPECT_THROW(LoadModelFile(dir + "/model.stl"), IoError);
  test::WriteTextFile(dir + "/box.obj", BoxObj({0.1, 0.1, 0.1}));
  SaveLibrary(dir + "/lib.psorr", {{"box", LoadModelFile(dir + "/box.obj")}});
  const std::string whole = test::ReadTextFile(dir + "/lib.psorr");
  test::WriteTextFile(dir + "/cut.psorr", whole.substr(0, whole.size() / 2));
  try {
    LoadLibraryModels(dir + "/cut.psorr");
    FAIL() << "a truncated library loaded";
  } catch (const IoError& e) {
    EXPECT_EQ(std::string(e.what()), dir + "/cut.psorr: model 0 is truncated or not BSON");
  }
}

// A library announces no size either: a file over the limit is refused
// before it is read (a sparse file: no disk is used).
TEST(ModelFiles, ALibraryFileOverTheLimitIsRefusedBeforeReading) {
  const std::string path = test::TempDir("psorr_huge") + "/huge.psorr";
  test::WriteTextFile(path, "x");
  std::filesystem::resize_file(path, kMaxModelLibraryBytes + 1);
  try {
    LoadLibraryModels(path);
    FAIL() << "no error";
  } catch (const IoError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": a 1.1 GB model library exceeds the 1 GiB limit");
  }
  std::filesystem::remove(path);
}

// A mesh in millimetres grew the sampling to gigabytes and a bare bad_alloc.
TEST(ModelFiles, AMeshInMillimetresIsRefusedWithTheUnits) {
  const std::string dir = test::TempDir("psorr_units");
  test::WriteTextFile(dir + "/mm.obj", BoxObj({100, 100, 100}));
  try {
    LoadModelFile(dir + "/mm.obj");
    FAIL() << "a 173 m mesh was sampled";
  } catch (const IoError& e) {
    EXPECT_EQ(std::string(e.what()), dir + "/mm.obj: the mesh is 173.2 m across; models are objects in metres, at "
                                           "most 5 m (one in millimetres needs scaling by 0.001)");
  }
  test::WriteTextFile(dir + "/big.obj", BoxObj({4, 2, 2}));
  try {
    LoadModelFile(dir + "/big.obj", 0.0005);
    FAIL() << "8 million points were sampled";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("needs 1.6e+08 points (the limit is 2000000): use a coarser spacing"),
              std::string::npos)
        << e.what();
  }
}

// A library whose models share a name would label every recognition with
// it; a name with a newline breaks every listing; NaN points poison the
// hash table. None is written or loaded.
TEST(ModelFiles, DuplicateOrMalformedNamesAndNonFinitePointsAreRefused) {
  const std::string dir = test::TempDir("psorr_names");
  test::WriteTextFile(dir + "/box.obj", BoxObj({0.1, 0.1, 0.1}));
  const OrientedPointSet box = LoadModelFile(dir + "/box.obj");
  const auto save_error = [&](const std::vector<std::pair<std::string, OrientedPointSet>>& models) {
    try {
      SaveLibrary(dir + "/lib.psorr", models);
    } catch (const IoError& e) {
      return std::string(e.what()).substr(dir.size() + 1);
    }
    return std::string("(saved)");
  };
  EXPECT_EQ(save_error({{"box", box}, {"box", box}}),
            "lib.psorr: model 1 ('box'): the name is used by an earlier model too");
  EXPECT_EQ(save_error({{"", box}}), "lib.psorr: model 0: the model name is empty");
  EXPECT_EQ(save_error({{"two\nlines", box}}),
            "lib.psorr: model 0 ('two\nlines'): the model name 'two\nlines' holds a space or control character (a "
            "recognition reports it as a word)");
  OrientedPointSet poisoned = box;
  poisoned.points[5].x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(save_error({{"box", poisoned}}), "lib.psorr: model 0 ('box'): point 5 or its normal is not finite");
  // Found by fuzz/model_library_fuzz.cc: finite but absurd coordinates
  // (-5e34) overflowed the recognition grid's int cells when the library
  // was loaded; normals that are not unit vectors skew every hash.
  OrientedPointSet far = box;
  far.points[3].x() = -5.2e34;
  EXPECT_EQ(save_error({{"box", far}}), "lib.psorr: model 0 ('box'): the model is 5.2e+34 m across; models are "
                                        "objects in metres, at most 5 m (one in millimetres needs scaling by 0.001)");
  OrientedPointSet skewed = box;
  skewed.normals[2] *= 3.0;
  EXPECT_EQ(save_error({{"box", skewed}}), "lib.psorr: model 0 ('box'): the normal of point 2 is not a unit vector");
  // A model cloud in millimetres (percas model add NAME cloud.pcd).
  PointCloud mm(64, 1);
  for (int i = 0; i < 64; ++i) mm.positions()[static_cast<std::size_t>(i)] = Eigen::Vector3f(i * 10.f, (i % 8) * 10.f, 500.f);
  WritePcd(dir + "/mm.pcd", mm, PcdEncoding::kBinary);
  try {
    LoadModelFile(dir + "/mm.pcd");
    FAIL() << "a 630 m model cloud was accepted";
  } catch (const IoError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(dir + "/mm.pcd: the model cloud is ", 0), 0u) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir + "/lib.psorr"));
  const auto r = test::RunTool("percas", {"model", "add", dir + "/cli.psorr", "", dir + "/box.obj"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("model add: the model name is empty"), std::string::npos) << r.err;
}

TEST(ModelFiles, PercasModelAddBuildsALibraryAndRefusesUnrecognisableModels) {
  const std::string dir = test::TempDir("psorr_cli");
  test::WriteTextFile(dir + "/box.obj", BoxObj({0.2, 0.12, 0.3}));
  const auto added = test::RunTool("percas", {"model", "add", dir + "/lib.psorr", "box", dir + "/box.obj"});
  ASSERT_EQ(added.exit_code, 0) << added.err;
  EXPECT_NE(added.out.find("added model 'box'"), std::string::npos) << added.out;
  EXPECT_NE(added.out.find("6 planes, 0 cylinders"), std::string::npos) << added.out;
  const auto again = test::RunTool("percas", {"model", "add", dir + "/lib.psorr", "box", dir + "/box.obj"});
  EXPECT_NE(again.out.find("replaced model 'box'"), std::string::npos) << again.out;
  test::WriteTextFile(dir + "/plate.obj", "v 0 0 0\nv 0.2 0 0\nv 0.2 0.2 0\nv 0 0.2 0\nf 1 2 3 4\n");
  const auto refused = test::RunTool("percas", {"model", "add", dir + "/lib.psorr", "plate", dir + "/plate.obj"});
  EXPECT_NE(refused.exit_code, 0);
  EXPECT_NE(refused.err.find("no two planes to hash"), std::string::npos) << refused.err;
  const auto listed = test::RunTool("percas", {"model", "ls", dir + "/lib.psorr"});
  ASSERT_EQ(listed.exit_code, 0) << listed.err;
  EXPECT_NE(listed.out.find("1 models"), std::string::npos) << listed.out;  // the plate was not stored
}

// What a user does (docs/psorr.md): generated scenes of workpieces, a
// library of their meshes, the recognition pipeline over the scenes.
TEST(PercasCli, GeneratedWorkpiecesAreRecognisedAtTheirTruthPoses) {
  const std::string dir = test::TempDir("psorr_workpieces");
  const auto synth = test::RunTool("percas", {"synth", "--workpieces", "-n", "3", "--seed", "1000", "-o", dir});
  ASSERT_EQ(synth.exit_code, 0) << synth.err;
  for (const char* name : {"l_bracket", "flanged_shaft", "boss_block"}) {
    const auto added = test::RunTool("percas", {"model", "add", dir + "/lib.psorr", name, dir + "/models/" + name + ".obj"});
    ASSERT_EQ(added.exit_code, 0) << added.err;
  }
  const auto run = test::RunTool("percas", {"run", test::SourceDir() + "/pipelines/recognition.yaml", "--set",
                                            "psorr.library=" + dir + "/lib.psorr", "--input", dir + "/pcd"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  int right = 0, wrong = 0;
  std::istringstream lines(run.out);
  std::string line;
  while (std::getline(lines, line)) {
    if (line.empty() || line[0] != '{') continue;
    const nlohmann::json frame = nlohmann::json::parse(line);
    const std::string stem = std::filesystem::path(frame["source"].get<std::string>()).stem().string();
    const nlohmann::json truth = nlohmann::json::parse(std::ifstream(dir + "/truth/" + stem + ".json"));
    for (const auto& object : frame["objects"]) {
      if (!object.contains("recognition")) continue;
      const auto& r = object["recognition"];
      const Eigen::Vector3d at(r["pose"]["position"][0], r["pose"]["position"][1], r["pose"]["position"][2]);
      bool matched = false;
      for (const auto& m : truth["models"]) {
        const Eigen::Vector3d t(m["pose_camera"]["position"][0], m["pose_camera"]["position"][1], m["pose_camera"]["position"][2]);
        matched = matched || (m["model"] == r["model"] && (t - at).norm() < 0.02);
      }
      (matched ? right : wrong) += 1;
    }
  }
  // Measured: 5 of the 6 instances (1.0-1.3 m away), none wrong.
  EXPECT_GE(right, 4);
  EXPECT_LE(wrong, 1);
}

TEST(ModelFiles, TheYcbCrackerBoxDecomposesIntoItsFaces) {
  const std::string mesh = test::SharedData("models/ycb/YcbCrackerBox/textured_simple_reoriented.obj");
  if (mesh.empty()) GTEST_SKIP() << "shared data absent";
  const OrientedPointSet box = LoadModelFile(mesh, 0.004);
  const PrimitiveGraph g = Decompose(box.points, box.normals);
  int planes = 0;
  std::size_t explained = 0;
  for (const auto& p : g.primitives) {
    planes += p.kind == PrimitiveKind::kPlane && p.inliers.size() > box.points.size() / 50;
    explained += p.inliers.size();
  }
  EXPECT_EQ(planes, 6);
  EXPECT_GT(explained, box.points.size() * 8 / 10);
}

// The shipped pipeline on rendered scenes: boxes with enough visible points
// are recognised as their model at their pose (up to the box's symmetry).
TEST(PsorrAnnotator, RecognisesRenderedBoxesAtTheirPoses) {
  const std::string dir = test::TempDir("psorr_scene");
  Registry registry;
  registry.LoadDefaultPlugins();
  int checked = 0, recognised = 0, wrong = 0;
  for (std::uint64_t seed = 300; seed < 330 && checked < 4; ++seed) {
    const synth::SceneSpec spec = synth::RandomScene(seed);
    const synth::ObjectSpec* box = nullptr;
    for (const auto& o : spec.objects) {
      if (o.shape == ShapeName::kBox && o.dimensions.minCoeff() > 0.08) box = &o;
    }
    if (!box) continue;
    test::WriteTextFile(dir + "/box.obj", BoxObj(box->dimensions));
    SaveLibrary(dir + "/lib.psorr", {{"box", LoadModelFile(dir + "/box.obj")}});
    Engine engine(LoadPipeline(test::SourceDir() + "/pipelines/recognition.yaml", registry,
                               {"psorr.library=" + dir + "/lib.psorr"}),
                  registry);
    synth::RenderedFrame frame = synth::Render(spec);
    Cas cas;
    cas.cloud() = frame.cloud;
    engine.Process(cas);
    const std::size_t k = static_cast<std::size_t>(box - spec.objects.data());
    for (const auto& h : cas.hypotheses()) {
      const auto label = synth::MajorityLabelOf(frame.labels, h.indices());
      if (label.label != synth::kFirstObjectLabel + k || h.indices().size() < 3000) continue;
      ++checked;
      const auto* r = h.Find<ModelRecognition>();
      if (!r) {
        std::printf("seed %llu: box not recognised\n", static_cast<unsigned long long>(seed));  // see docs/psorr.md
        continue;
      }
      Eigen::Isometry3d model_to_world = Eigen::Isometry3d::Identity();
      model_to_world.rotate(Eigen::AngleAxisd(box->yaw, Eigen::Vector3d::UnitZ()));
      model_to_world.translation() = Eigen::Vector3d(box->position.x(), box->position.y(),
                                                     spec.table.height + box->dimensions.z() / 2);
      const Eigen::Isometry3d truth = spec.camera_to_world.inverse() * model_to_world;
      Eigen::Isometry3d found = Eigen::Isometry3d::Identity();
      found.linear() = Eigen::Quaterniond(r->orientation.w(), r->orientation.x(), r->orientation.y(), r->orientation.z())
                           .toRotationMatrix();
      found.translation() = r->position;
      const double error = CornerError(box->dimensions, found, truth);
      std::printf("seed %llu: recognised, corner error %.1f mm\n", static_cast<unsigned long long>(seed), 1000 * error);
      if (error < 0.015) {
        ++recognised;
      } else {
        ++wrong;
      }
    }
  }
  // All but one box are recognised at their pose so far (docs/psorr.md: a
  // face seen as a thin sliver can lead to a wrong pose).
  ASSERT_GE(checked, 3);
  EXPECT_GE(recognised, checked - 1) << recognised << " of " << checked;
  EXPECT_LE(wrong, 1) << wrong << " of " << checked << " at a wrong pose";
}

}  // namespace
}  // namespace percas::annotators::psorr
