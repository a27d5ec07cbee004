#include <gtest/gtest.h>

#include <filesystem>

#include "percas/error.h"
#include "percas/io/image_io.h"
#include "percas/io/natural_order.h"
#include "percas/io/pcd_io.h"
#include "percas/io/pcd_source.h"
#include "percas/io/rgbd_source.h"
#include "support/test_support.h"

namespace percas {
namespace {

std::string ReadError(const FrameSource& source, std::size_t index) {
  try {
    source.Read(index);
  } catch (const IoError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(NaturalOrder, DigitRunsCompareByValue) {
  EXPECT_TRUE(NaturalLess("frame2", "frame10"));
  EXPECT_FALSE(NaturalLess("frame10", "frame2"));
  EXPECT_TRUE(NaturalLess("a", "b"));
  EXPECT_TRUE(NaturalLess("img9.png", "img10.png"));
  EXPECT_FALSE(NaturalLess("x1", "x1"));
  EXPECT_TRUE(NaturalLess("x1", "x1a"));
}

// A PNG header claiming 100000 x 100000 pixels is refused by size before
// OpenCV allocates for it or fails with its own assertion text.
TEST(ImageIo, AbsurdPngSizeIsANamedErrorBeforeDecoding) {
  const std::string path = test::TempDir("png_absurd") + "/huge.png";
  std::string bytes("\x89PNG\r\n\x1a\n", 8);
  bytes += std::string("\0\0\0\x0dIHDR", 8);
  bytes += std::string("\x00\x01\x86\xa0\x00\x01\x86\xa0", 8);  // 100000 x 100000
  bytes += std::string("\x08\x02\0\0\0", 5) + std::string(4, '\0') + std::string(64, '\0');
  test::WriteTextFile(path, bytes);
  for (const auto read : {&ReadColorImage, &ReadDepthImage}) {
    try {
      read(path);
      FAIL() << "an absurd PNG was decoded";
    } catch (const IoError& e) {
      EXPECT_STREQ(e.what(), (path + ": the PNG header announces 100000 x 100000 pixels (the limit is 67108864 "
                                     "pixels)").c_str());
    }
  }
}

// OpenCV decodes by content: a "PNG" holding a TIFF or JPEG 2000 stream
// reached decoders no recording uses (fuzz/rgbd_fuzz.cc).
TEST(ImageIo, OnlyPngJpegAndPnmAreDecoded) {
  const std::string dir = test::TempDir("image_formats");
  test::WriteTextFile(dir + "/tiff.png", std::string("II*\0\x08\0\0\0", 8) + std::string(64, '\0'));
  test::WriteTextFile(dir + "/j2k.png", std::string("\0\0\0\x0cjP  \r\n\x87\n", 12) + std::string(64, '\0'));
  test::WriteTextFile(dir + "/short.png", std::string("\x89PNG\r\n\x1a\n\0\0", 10));
  for (const char* name : {"tiff.png", "j2k.png"}) {
    try {
      ReadColorImage(dir + "/" + name);
      FAIL() << name << " was decoded";
    } catch (const IoError& e) {
      EXPECT_EQ(std::string(e.what()),
                dir + "/" + name + ": not a PNG, JPEG or PGM/PPM image (frames are read in those formats only)");
    }
  }
  try {
    ReadDepthImage(dir + "/short.png");
    FAIL() << "a truncated PNG was decoded";
  } catch (const IoError& e) {
    EXPECT_EQ(std::string(e.what()), dir + "/short.png: truncated PNG (no complete IHDR chunk)");
  }
  // The formats recordings use still read.
  Image gray(4, 3, PixelFormat::kRgb8);
  for (const char* name : {"ok.png", "ok.jpg", "ok.ppm"}) {
    WriteImage(dir + "/" + name, gray);
    EXPECT_EQ(ReadColorImage(dir + "/" + name).width(), 4) << name;
  }
}

TEST(PcdSource, NaturalOrderPosesAndStamps) {
  const auto dir = test::TempDir("pcd_source");
  for (const char* name : {"f10", "f2", "f1"}) {
    WritePcd(dir + "/" + name + ".pcd", test::MakePlaneCloud(5, 4, 1.f), PcdEncoding::kBinary);
  }
  WritePcd(dir + "/rgb_1522249987296654516.pcd", test::MakePlaneCloud(5, 4, 1.f), PcdEncoding::kBinary);
  test::WriteTextFile(dir + "/notes.txt", "ignored");
  test::WriteTextFile(dir + "/poses.txt", "# stem tx ty tz qx qy qz qw\nf2 1 2 3 0 0 0 1\n");
  PcdSource source({dir});
  ASSERT_EQ(source.size(), 4u);
  EXPECT_EQ(std::filesystem::path(source.source_of(0)).filename(), "f1.pcd");
  EXPECT_EQ(std::filesystem::path(source.source_of(1)).filename(), "f2.pcd");
  EXPECT_EQ(std::filesystem::path(source.source_of(2)).filename(), "f10.pcd");
  const Cas f2 = source.Read(1);
  EXPECT_EQ(f2.frame_id(), "f2");
  ASSERT_TRUE(f2.camera_to_world().has_value());
  EXPECT_TRUE(f2.camera_to_world()->translation().isApprox(Eigen::Vector3d(1, 2, 3)));
  EXPECT_FALSE(source.Read(0).camera_to_world().has_value());
  EXPECT_TRUE(f2.color().has_value());  // organized + coloured: the image view too
  EXPECT_EQ(f2.color()->width(), 5);
  EXPECT_EQ(source.Read(3).stamp_ns(), 1522249987296654516LL);
}

// PCL's VIEWPOINT is the sensor's pose in the frame the points are given
// in: the frame's pose, with the points brought into the sensor's frame.
// Without one (or with the identity) the cloud is as in the file.
TEST(PcdSource, ViewpointHeaderIsTheCameraPose) {
  const auto dir = test::TempDir("pcd_viewpoint");
  // The sensor at (1, 2, 3), turned 90° about z.
  test::WriteTextFile(dir + "/posed.pcd",
                      "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\n"
                      "VIEWPOINT 1 2 3 0.70710678 0 0 0.70710678\nPOINTS 2\nDATA ascii\n1 3 3\n1 2 5\n");
  test::WriteTextFile(dir + "/plain.pcd",
                      "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 1\n"
                      "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1\nDATA ascii\n1 3 3\n");
  const PcdSource posed({dir + "/posed.pcd"});
  const Cas cas = posed.Read(0);
  ASSERT_TRUE(cas.camera_to_world().has_value());
  EXPECT_TRUE(cas.camera_to_world()->translation().isApprox(Eigen::Vector3d(1, 2, 3), 1e-6));
  // World (1, 3, 3) is 1 m along world y from the sensor: its x axis after the turn.
  EXPECT_TRUE(cas.cloud()->positions()[0].isApprox(Eigen::Vector3f(1, 0, 0), 1e-5f)) << cas.cloud()->positions()[0];
  EXPECT_TRUE(cas.cloud()->positions()[1].isApprox(Eigen::Vector3f(0, 0, 2), 1e-5f)) << cas.cloud()->positions()[1];
  EXPECT_TRUE((*cas.camera_to_world() * cas.cloud()->positions()[1].cast<double>()).isApprox(Eigen::Vector3d(1, 2, 5), 1e-5));
  const PcdSource plain({dir + "/plain.pcd"});
  const Cas unposed = plain.Read(0);
  EXPECT_FALSE(unposed.camera_to_world().has_value());
  EXPECT_TRUE(unposed.cloud()->positions()[0].isApprox(Eigen::Vector3f(1, 3, 3)));
}

// A VIEWPOINT that would put the points behind the sensor is not where they
// were seen from: it is ignored with a warning naming the file, and the
// points stay as in the file. PCL's own mug scene says 180° about x for a
// cloud already in its camera's frame; taken as the pose, every point was
// behind the camera and the tabletop pipeline found no plane at all.
TEST(PcdSource, AViewpointWithThePointsBehindTheSensorIsIgnored) {
  const auto dir = test::TempDir("pcd_viewpoint_behind");
  test::WriteTextFile(dir + "/flipped.pcd",
                      "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\n"
                      "VIEWPOINT 0 0 0 0 1 0 0\nPOINTS 2\nDATA ascii\n1 3 3\n1 2 5\n");
  const Cas cas = PcdSource({dir + "/flipped.pcd"}).Read(0);
  EXPECT_FALSE(cas.camera_to_world().has_value());
  EXPECT_TRUE(cas.cloud()->positions()[0].isApprox(Eigen::Vector3f(1, 3, 3)));
  ASSERT_EQ(cas.warnings().size(), 1u);
  EXPECT_EQ(cas.warnings()[0].message,
            dir + "/flipped.pcd: its VIEWPOINT would put 100 % of the points behind the sensor; ignored (no camera "
                  "pose, points as in the file)");
}

TEST(PcdSourceReal, PclsMugSceneKeepsItsPointsInFrontOfTheCamera) {
  PERCAS_REQUIRE_SHARED(path, "real/pcl/table_scene_mug_stereo_textured.pcd");
  const Cas cas = PcdSource({path}).Read(0);
  EXPECT_FALSE(cas.camera_to_world().has_value());
  std::size_t in_front = 0, valid = 0;
  for (const auto& p : cas.cloud()->positions()) {
    if (!PointCloud::IsValid(p)) continue;
    ++valid;
    in_front += p.z() > 0;
  }
  EXPECT_GT(valid, 100000u);
  EXPECT_EQ(in_front, valid);
}

TEST(PcdSource, EachDirectoryKeepsItsOwnPoses) {
  const auto a = test::TempDir("pcd_source_dir_a");
  const auto b = test::TempDir("pcd_source_dir_b");
  for (const auto& dir : {a, b}) {
    for (const char* name : {"f1", "f2"}) {
      WritePcd(dir + "/" + name + ".pcd", test::MakePlaneCloud(2, 2, 1.f), PcdEncoding::kBinary);
    }
  }
  // Ordered (stem-less) poses: the n-th line is the n-th frame of that directory.
  test::WriteTextFile(a + "/poses.txt", "1 0 0 0 0 0 1\n2 0 0 0 0 0 1\n");
  test::WriteTextFile(b + "/poses.txt", "3 0 0 0 0 0 1\n4 0 0 0 0 0 1\n");
  PcdSource source({a, b});
  ASSERT_EQ(source.size(), 4u);
  std::vector<double> x;
  for (std::size_t i = 0; i < 4; ++i) {
    const Cas cas = source.Read(i);
    ASSERT_TRUE(cas.camera_to_world().has_value()) << i;
    x.push_back(cas.camera_to_world()->translation().x());
  }
  EXPECT_EQ(x, (std::vector<double>{1, 2, 3, 4}));
  // A single file only takes a stem-keyed pose.
  PcdSource single({a + "/f2.pcd"});
  EXPECT_FALSE(single.Read(0).camera_to_world().has_value());
}

TEST(PcdSource, MissingInputsAreNamed) {
  try {
    PcdSource source({"/no/such/dir"});
    FAIL();
  } catch (const IoError& e) {
    EXPECT_STREQ(e.what(), "/no/such/dir: no such file or directory");
  }
  const auto empty = test::TempDir("pcd_source_empty");
  EXPECT_THROW(PcdSource({empty}), IoError);
}

TEST(PcdSource, ViewpointSidecarFiles) {
  const auto dir = test::TempDir("pcd_source_vp");
  WritePcd(dir + "/a.pcd", test::MakePlaneCloud(2, 2, 1.f), PcdEncoding::kBinary);
  WritePcd(dir + "/b.pcd", test::MakePlaneCloud(2, 2, 1.f), PcdEncoding::kBinary);
  test::WriteTextFile(dir + "/a.vp", "[translation]\nx=1\ny=2\nz=3\n[rotation]\nx=0\ny=0\nz=0\nw=1\n");
  test::WriteTextFile(dir + "/b.vp", "[translation]\nx=1\ny=2\n[rotation]\nx=0\ny=0\nz=0\nw=1\n");
  PcdSource source({dir});
  const Cas a = source.Read(0);
  ASSERT_TRUE(a.camera_to_world().has_value());
  EXPECT_TRUE(a.camera_to_world()->translation().isApprox(Eigen::Vector3d(1, 2, 3)));
  try {
    source.Read(1);
    FAIL();
  } catch (const IoError& e) {
    EXPECT_STREQ(e.what(), (dir + "/b.vp: missing translation.z").c_str());
  }
}

TEST(PcdSource, MalformedPoseFileNamesTheLine) {
  const auto dir = test::TempDir("pcd_source_poses");
  WritePcd(dir + "/a.pcd", test::MakePlaneCloud(2, 2, 1.f), PcdEncoding::kBinary);
  test::WriteTextFile(dir + "/poses.txt", "a 1 2 3 0 0 0 1\nb 1 2 x 0 0 0 1\n");
  try {
    PcdSource source({dir});
    FAIL();
  } catch (const IoError& e) {
    EXPECT_STREQ(e.what(), (dir + "/poses.txt:2: 'x' is not a number").c_str());
  }
  // A NaN pose would put every object nowhere (0 objects, exit 0).
  test::WriteTextFile(dir + "/poses.txt", "a 1 2 nan 0 0 0 1\n");
  try {
    PcdSource source({dir});
    FAIL();
  } catch (const IoError& e) {
    EXPECT_STREQ(e.what(), (dir + "/poses.txt:1: 'nan' is not a finite number").c_str());
  }
}

class RgbdSourceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::TempDir("rgbd_source");
    test::WriteTextFile(dir_ + "/camera.yaml", "width: 4\nheight: 3\nfx: 2\nfy: 2\ncx: 1.5\ncy: 1\n");
    std::filesystem::create_directories(dir_ + "/rgb");
    std::filesystem::create_directories(dir_ + "/depth");
    for (const char* stem : {"10", "9"}) {
      Image rgb(4, 3, PixelFormat::kRgb8);
      rgb.row<std::uint8_t>(1)[3 * 2] = 200;  // pixel (2, 1) red
      Image depth(4, 3, PixelFormat::kMono16);
      depth.row<std::uint16_t>(1)[2] = 1500;  // 1.5 m at (2, 1)
      depth.row<std::uint16_t>(0)[0] = 500;
      WriteImage(dir_ + "/rgb/" + stem + ".png", rgb);
      WriteImage(dir_ + "/depth/" + stem + ".png", depth);
    }
  }
  std::string dir_;
};

TEST_F(RgbdSourceTest, BackProjectsDepthWithIntrinsics) {
  RgbdSource source(dir_);
  ASSERT_EQ(source.size(), 2u);
  EXPECT_EQ(std::filesystem::path(source.source_of(0)).filename(), "9.png");
  const Cas cas = source.Read(0);
  ASSERT_TRUE(cas.cloud() && cas.color() && cas.depth() && cas.intrinsics());
  const PointCloud& cloud = *cas.cloud();
  EXPECT_EQ(cloud.width(), 4);
  EXPECT_EQ(cloud.CountValid(), 2u);  // zero depth stays NaN
  const Eigen::Vector3f p = cloud.positions()[1 * 4 + 2];
  EXPECT_FLOAT_EQ(p.z(), 1.5f);
  EXPECT_FLOAT_EQ(p.x(), (2 - 1.5f) * 1.5f / 2);
  EXPECT_FLOAT_EQ(p.y(), 0.f);
  EXPECT_EQ(cloud.colors()[1 * 4 + 2], (Rgb{200, 0, 0}));
  const Eigen::Vector3f q = cloud.positions()[0];
  EXPECT_FLOAT_EQ(q.x(), (0 - 1.5f) * 0.5f / 2);
  EXPECT_FLOAT_EQ(q.y(), (0 - 1.f) * 0.5f / 2);
}

TEST_F(RgbdSourceTest, MissingPartnerAndWrongSizeAreReportedPerFrame) {
  Image lonely(4, 3, PixelFormat::kRgb8);
  WriteImage(dir_ + "/rgb/11.png", lonely);
  Image small(2, 2, PixelFormat::kMono16);
  WriteImage(dir_ + "/depth/12.png", small);
  WriteImage(dir_ + "/rgb/12.png", lonely);
  RgbdSource source(dir_);
  ASSERT_EQ(source.size(), 4u);
  EXPECT_EQ(ReadError(source, 2), dir_ + "/rgb/11.png: no depth image with the stem '11'");
  EXPECT_EQ(ReadError(source, 3), dir_ + "/depth/12.png: image is 2x2 but camera.yaml says 4x3");
  EXPECT_EQ(ReadError(source, 1), "(no error)");
}

TEST_F(RgbdSourceTest, CameraYamlErrorsNameFileAndKey) {
  test::WriteTextFile(dir_ + "/camera.yaml", "width: 4\nheight: 3\nfx: 2\nfy: 2\ncx: 1.5\ncy: 1\nfz: 3\n");
  try {
    RgbdSource source(dir_);
    FAIL();
  } catch (const IoError& e) {
    EXPECT_STREQ(e.what(), (dir_ + "/camera.yaml:7: unknown key 'fz' (allowed: width height fx fy cx "
                                   "cy depth_scale)").c_str());
  }
  test::WriteTextFile(dir_ + "/camera.yaml", "width: 4\nheight: 3\nfx: -2\nfy: 2\ncx: 1.5\ncy: 1\n");
  EXPECT_THROW(RgbdSource source(dir_), IoError);
  test::WriteTextFile(dir_ + "/camera.yaml", "width: 4\nheight: 3\nfy: 2\ncx: 1.5\ncy: 1\n");
  try {
    RgbdSource source(dir_);
    FAIL();
  } catch (const IoError& e) {
    EXPECT_STREQ(e.what(), (dir_ + "/camera.yaml: missing key 'fx'").c_str());
  }
  const auto error_of = [&](const std::string& yaml) {
    test::WriteTextFile(dir_ + "/camera.yaml", yaml);
    try {
      RgbdSource source(dir_);
    } catch (const IoError& e) {
      return std::string(e.what()).substr(dir_.size() + 1);
    }
    return std::string("(no error)");
  };
  EXPECT_EQ(error_of("width: 4\nheight: 3\nfx: 2\nfy: 2\ncx: 1.5\ncy: 1\nfx: 9\n"),
            "camera.yaml:7: key 'fx' is given twice");
  EXPECT_EQ(error_of("width: 640.7\nheight: 3\nfx: 2\nfy: 2\ncx: 1.5\ncy: 1\n"),
            "camera.yaml:1: 'width' must be a whole number of pixels up to 65535, got '640.7'");
  EXPECT_EQ(error_of("width: 4\nheight: 1e10\nfx: 2\nfy: 2\ncx: 1.5\ncy: 1\n"),
            "camera.yaml:2: 'height' must be a whole number of pixels up to 65535, got '1e10'");
  EXPECT_EQ(error_of("width: 4\n[height]: 3\n"), "camera.yaml:2: a key must be a name");
}

TEST(RgbdReal, SlambookSequenceWithOrderedPoses) {
  PERCAS_REQUIRE_SHARED(dir, "real/slambook-dining");
  RgbdSource source(dir);
  ASSERT_EQ(source.size(), 5u);
  const Cas cas = source.Read(0);
  EXPECT_EQ(cas.intrinsics()->fx, 518.0);
  EXPECT_GT(cas.cloud()->CountValid(), 100000u);
  ASSERT_TRUE(cas.camera_to_world().has_value());
  EXPECT_NEAR(cas.camera_to_world()->translation().x(), -0.228993, 1e-6);
  ASSERT_TRUE(source.Read(4).camera_to_world().has_value());
}

TEST(RgbdReal, RoboSherlockKitchenFlatLayoutWithViewpointFile) {
  PERCAS_REQUIRE_SHARED(dir, "real/robosherlock-kitchen");
  RgbdSource source(dir);
  ASSERT_EQ(source.size(), 1u);
  const Cas cas = source.Read(0);
  EXPECT_EQ(cas.stamp_ns(), 1522249987296654516LL);
  ASSERT_TRUE(cas.camera_to_world().has_value());  // from viewpoint_<stem>.vp
  EXPECT_NEAR(cas.camera_to_world()->translation().z(), 1.760803, 1e-6);
  // The PR2's Kinect looks down: its optical z axis points below the horizon.
  EXPECT_LT(cas.camera_to_world()->linear().col(2).z(), -0.3);
  EXPECT_EQ(cas.cloud()->width(), 640);
  EXPECT_GT(cas.cloud()->CountValid(), 100000u);
}

}  // namespace
}  // namespace percas
