#include "percas/io/obj_io.h"

#include <gtest/gtest.h>

#include <fstream>
#include <filesystem>

#include "percas/error.h"
#include "percas/io/file_limits.h"
#include "support/test_support.h"

namespace percas {
namespace {

std::string Write(const std::string& dir, const std::string& name, const std::string& text) {
  const std::string path = dir + "/" + name;
  std::ofstream(path) << text;
  return path;
}

TEST(ObjIo, ReadsPolygonsAsTrianglesWithAllIndexForms) {
  const std::string dir = test::TempDir("obj_io");
  // A unit square as one quad (v/vt/vn indices) and a triangle by negative indices.
  const std::string path = Write(dir, "square.obj",
                                 "# comment\nmtllib x.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\n"
                                 "f 1/1/1 2/1/1 3//1 4\nv 0 0 1\nf -1 -5 -4\n");
  const TriangleMesh mesh = ReadObj(path);
  ASSERT_EQ(mesh.vertices.size(), 5u);
  ASSERT_EQ(mesh.triangles.size(), 3u);
  EXPECT_EQ(mesh.triangles[0], Eigen::Vector3i(0, 1, 2));
  EXPECT_EQ(mesh.triangles[1], Eigen::Vector3i(0, 2, 3));
  EXPECT_EQ(mesh.triangles[2], Eigen::Vector3i(4, 0, 1));
  EXPECT_NEAR(mesh.Area(), 1.0 + 0.5, 1e-12);
  EXPECT_TRUE(mesh.Bounds().max().isApprox(Eigen::Vector3d(1, 1, 1)));
}

TEST(ObjIo, WriteThenReadGivesTheSameMesh) {
  const std::string dir = test::TempDir("obj_io");
  TriangleMesh mesh;
  mesh.vertices = {{0.1, -0.2, 0.3}, {1.25, 0, 0}, {0, 2.5e-3, 1}};
  mesh.triangles = {{0, 1, 2}, {2, 1, 0}};
  WriteObj(dir + "/m.obj", mesh);
  const TriangleMesh back = ReadObj(dir + "/m.obj");
  ASSERT_EQ(back.vertices.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_TRUE(back.vertices[i].isApprox(mesh.vertices[i], 1e-9));
  EXPECT_EQ(back.triangles, mesh.triangles);
}

// An OBJ announces no size: what reading it holds grows with the file, so
// the file is bounded (a sparse file: no disk is used).
TEST(ObjIo, AMeshFileOverTheLimitIsRefusedBeforeReading) {
  const std::string path = test::TempDir("obj_io_limit") + "/huge.obj";
  std::ofstream(path) << "v 0 0 0\n";
  std::filesystem::resize_file(path, kMaxObjFileBytes + 1);
  try {
    ReadObj(path);
    FAIL() << "no error";
  } catch (const IoError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": a 268.4 MB OBJ mesh exceeds the 256 MiB limit");
  }
  std::filesystem::remove(path);
}

TEST(ObjIo, BadFilesNameTheFileAndLine) {
  const std::string dir = test::TempDir("obj_io");
  const auto message = [](const std::string& path) {
    try {
      ReadObj(path);
    } catch (const IoError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string missing = Write(dir, "missing.obj", "v 0 0 0\nv 1 0 0\nf 1 2 3\n");
  EXPECT_EQ(message(missing), missing + ":3: face vertex '3' does not exist");
  const std::string vertex = Write(dir, "vertex.obj", "v 0 0\n");
  EXPECT_EQ(message(vertex), vertex + ":1: a vertex needs three finite numbers x y z");
  const std::string edge = Write(dir, "edge.obj", "v 0 0 0\nv 1 0 0\nf 1 2\n");
  EXPECT_EQ(message(edge), edge + ":3: a face needs at least 3 vertices");
  const std::string empty = Write(dir, "empty.obj", "v 0 0 0\n");
  EXPECT_EQ(message(empty), empty + ": no faces");
  EXPECT_EQ(message(dir + "/absent.obj"), dir + "/absent.obj: cannot open the mesh");
  // 2^32 + 1 once wrapped to vertex 1 and silently indexed another vertex.
  const std::string wrapped = Write(dir, "wrapped.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 4294967297 2 3\n");
  EXPECT_EQ(message(wrapped), wrapped + ":4: face vertex '4294967297' does not exist");
  const std::string text = Write(dir, "text.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1x 2 3\n");
  EXPECT_EQ(message(text), text + ":4: face vertex '1x' does not exist");
}

}  // namespace
}  // namespace percas
