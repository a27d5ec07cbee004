#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include "percas/error.h"
#include "io/pcd_direct_reader.h"  // internal: the header checks it exports for tests
#include "percas/io/pcd_io.h"
#include "support/test_support.h"

namespace percas {
namespace {
namespace fs = std::filesystem;

std::string ErrorOf(const std::string& path) {
  try {
    ReadPcd(path);
  } catch (const IoError& e) {
    return e.what();
  }
  return "(no error)";
}

// Writes `text` as dir/name.pcd and returns the reader's error without the
// path it must start with.
std::string ErrorOfText(const std::string& dir, const std::string& name, const std::string& text) {
  const std::string path = dir + "/" + name + ".pcd";
  test::WriteTextFile(path, text);
  const std::string message = ErrorOf(path);
  EXPECT_EQ(message.rfind(path + ": ", 0), 0u) << message;
  return message.rfind(path + ": ", 0) == 0 ? message.substr(path.size() + 2) : message;
}

void Truncate(const std::string& path, std::uintmax_t keep) { fs::resize_file(path, keep); }

PointCloud MakeRichCloud() {
  PointCloud cloud = test::MakePlaneCloud(7, 5, 1.5f, 3);
  auto& normals = cloud.EnableNormals();
  auto& labels = cloud.EnableLabels();
  auto& curvature = cloud.Attribute("curvature");
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    normals[i] = Eigen::Vector3f(0, 0, -1);
    labels[i] = static_cast<std::uint32_t>(i % 4);
    curvature[i] = 0.01f * static_cast<float>(i);
  }
  return cloud;
}

void ExpectSameCloud(const PointCloud& a, const PointCloud& b) {
  ASSERT_EQ(a.width(), b.width());
  ASSERT_EQ(a.height(), b.height());
  ASSERT_EQ(a.has_colors(), b.has_colors());
  ASSERT_EQ(a.has_normals(), b.has_normals());
  ASSERT_EQ(a.has_labels(), b.has_labels());
  for (std::size_t i = 0; i < a.size(); ++i) {
    const bool valid = PointCloud::IsValid(a.positions()[i]);
    ASSERT_EQ(valid, PointCloud::IsValid(b.positions()[i])) << "point " << i;
    if (valid) {
      ASSERT_TRUE(a.positions()[i].isApprox(b.positions()[i], 1e-6f)) << "point " << i;
    }
    if (a.has_colors()) {
      ASSERT_EQ(a.colors()[i], b.colors()[i]) << "point " << i;
    }
    if (a.has_labels()) {
      ASSERT_EQ(a.labels()[i], b.labels()[i]) << "point " << i;
    }
  }
}

class PcdEncodings : public ::testing::TestWithParam<PcdEncoding> {};

TEST_P(PcdEncodings, RoundTripKeepsLayoutNaNsAndExtraFields) {
  const auto dir = test::TempDir("pcd_roundtrip");
  const PointCloud in = MakeRichCloud();
  const auto path = dir + "/rich.pcd";
  WritePcd(path, in, GetParam());
  const PointCloud out = ReadPcd(path);
  ExpectSameCloud(in, out);
  EXPECT_EQ(out.CountValid(), 35u - 12u);
  ASSERT_NE(out.FindAttribute("curvature"), nullptr);
  EXPECT_FLOAT_EQ((*out.FindAttribute("curvature"))[20], 0.2f);
  EXPECT_EQ(out.normals()[4], Eigen::Vector3f(0, 0, -1));
}

INSTANTIATE_TEST_SUITE_P(AllEncodings, PcdEncodings,
                         ::testing::Values(PcdEncoding::kAscii, PcdEncoding::kBinary,
                                           PcdEncoding::kBinaryCompressed));

// Offset of the point data: just after the "DATA ..." line.
std::size_t DataOffset(const std::string& path) {
  const std::string text = test::ReadTextFile(path);
  const auto data = text.find("\nDATA ");
  return text.find('\n', data + 1) + 1;
}

TEST(PcdRead, TruncatedBinaryNamesFileAndSizes) {
  const auto dir = test::TempDir("pcd_truncated");
  const auto path = dir + "/cut.pcd";
  std::string text =
      "VERSION .7\nFIELDS x y z rgba\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 10\n"
      "HEIGHT 10\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 100\nDATA binary\n";
  text += std::string(1500, '\0');  // 100 points of 16 bytes need 1600
  test::WriteTextFile(path, text);
  const auto message = ErrorOf(path);
  EXPECT_EQ(message, path + ": truncated: the header announces 100 points (1600 bytes of binary "
                            "data) but only 1500 bytes follow it");
}

TEST(PcdRead, TruncatedCompressedAndAsciiAreErrorsNotCrashes) {
  const auto dir = test::TempDir("pcd_truncated2");
  const auto compressed = dir + "/cut_compressed.pcd";
  WritePcd(compressed, test::MakePlaneCloud(30, 20, 1.f), PcdEncoding::kBinaryCompressed);
  Truncate(compressed, DataOffset(compressed) + 8 + 50);
  EXPECT_EQ(ErrorOf(compressed).rfind(compressed + ": truncated: the compressed block announces ", 0), 0u)
      << ErrorOf(compressed);
  Truncate(compressed, DataOffset(compressed) + 3);
  EXPECT_EQ(ErrorOf(compressed), compressed + ": truncated: the compressed data block is missing");

  const auto ascii = dir + "/cut_ascii.pcd";
  WritePcd(ascii, test::MakePlaneCloud(30, 20, 1.f), PcdEncoding::kAscii);
  Truncate(ascii, fs::file_size(ascii) / 2);
  const std::string message = ErrorOf(ascii);
  EXPECT_EQ(message.rfind(ascii + ": ", 0), 0u) << message;
  EXPECT_TRUE(message.find("data line ") != std::string::npos ||
              message.find("truncated: the ascii data holds ") != std::string::npos)
      << message;
}

TEST(PcdRead, MissingEmptyGarbageAndFieldlessFiles) {
  const auto dir = test::TempDir("pcd_bad");
  EXPECT_EQ(ErrorOf(dir + "/none.pcd"), dir + "/none.pcd: no such PCD file");
  test::WriteTextFile(dir + "/empty.pcd", "");
  EXPECT_EQ(ErrorOf(dir + "/empty.pcd"), dir + "/empty.pcd: the file is empty");
  test::WriteTextFile(dir + "/garbage.pcd", "hello world\n");
  EXPECT_EQ(ErrorOf(dir + "/garbage.pcd"), dir + "/garbage.pcd: not a PCD file (no FIELDS in the header)");
  test::WriteTextFile(dir + "/nopoints.pcd",
                      "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 0\nHEIGHT 1\n"
                      "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 0\nDATA binary\n");
  EXPECT_EQ(ErrorOf(dir + "/nopoints.pcd"), dir + "/nopoints.pcd: the PCD header announces no points");
  test::WriteTextFile(dir + "/intensity.pcd",
                      "VERSION .7\nFIELDS intensity\nSIZE 4\nTYPE F\nCOUNT 1\nWIDTH 2\nHEIGHT 1\n"
                      "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA ascii\n1\n2\n");
  EXPECT_EQ(ErrorOf(dir + "/intensity.pcd"), dir + "/intensity.pcd: the cloud has no x, y, z fields");
}

// Headers that announce impossible or absurd layouts are refused with the
// key and value before any reader allocates: no segfault, no endless loop,
// no 160 GB request ending as a bare bad_alloc.
TEST(PcdRead, AbsurdHeadersAreNamedErrorsBeforeAnyAllocation) {
  const auto dir = test::TempDir("pcd_absurd");
  const auto header = [](const std::string& fields, const std::string& size, const std::string& type,
                         const std::string& count, const std::string& width, const std::string& height,
                         const std::string& data) {
    return "VERSION .7\nFIELDS " + fields + "\nSIZE " + size + "\nTYPE " + type + "\nCOUNT " + count +
           "\nWIDTH " + width + "\nHEIGHT " + height + "\nVIEWPOINT 0 0 0 1 0 0 0\nDATA " + data + "\n";
  };
  // Headers followed by a page of zeros: enough data for the small ones.
  const auto error_for = [&](const std::string& name, const std::string& text) {
    return ErrorOfText(dir, name, text + std::string(4096, '\0'));
  };
  EXPECT_EQ(error_for("count_negative", header("x y z", "4 4 4", "F F F", "-1 1 1", "2", "1", "binary")),
            "COUNT of field 'x' is '-1' (expected 1 to 100000)");
  EXPECT_EQ(error_for("count_huge", header("x y z", "4 4 4", "F F F", "1 1 4294967295", "2", "1", "ascii")),
            "COUNT of field 'z' is '4294967295' (expected 1 to 100000)");
  EXPECT_EQ(error_for("size_negative", header("x y z", "-4 4 4", "F F F", "1 1 1", "2", "1", "binary")),
            "SIZE of field 'x' is '-4' (expected 1, 2, 4 or 8 bytes)");
  EXPECT_EQ(error_for("size_one_float", header("x y z", "1 4 4", "F F F", "1 1 1", "2", "1", "binary")),
            "field 'x' is TYPE F of SIZE 1 (a float has 4 or 8 bytes)");
  EXPECT_EQ(error_for("type_unknown", header("x y z", "4 4 4", "F Q F", "1 1 1", "2", "1", "binary")),
            "TYPE of field 'y' is 'Q' (expected F, I or U)");
  EXPECT_EQ(error_for("sizes_short", header("x y z", "4 4", "F F F", "1 1 1", "2", "1", "binary")),
            "SIZE lists 2 values for 3 FIELDS");
  EXPECT_EQ(error_for("width_negative", header("x y z", "4 4 4", "F F F", "1 1 1", "-5", "1", "binary")),
            "WIDTH is '-5' (expected 1 to 50000000)");
  EXPECT_EQ(error_for("huge", header("x y z", "4 4 4", "F F F", "1 1 1", "100000", "100000", "binary")),
            "WIDTH x HEIGHT = 100000 x 100000 = 10000000000 points, above the limit of 50000000");
  // 10000 x 10000 is within the limit but not within the file.
  EXPECT_EQ(error_for("big", header("x y z", "4 4 4", "F F F", "1 1 1", "10000", "1000", "binary")),
            "truncated: the header announces 10000000 points (120000000 bytes of binary data) but only 4096 bytes "
            "follow it");
  EXPECT_EQ(error_for("big_ascii", header("x y z", "4 4 4", "F F F", "1 1 1", "10000", "1000", "ascii")),
            "truncated: the header announces 10000000 points of 3 values but only 4096 bytes of ascii data follow it");
  // PCL reads "DATAFIELDS" as a DATA line and threw std::out_of_range out
  // of its reader (found by fuzz/pcd_fuzz.cc); a repeated keyword meant
  // different things to percas's reader and PCL's.
  EXPECT_EQ(error_for("unknown_keyword", "DATAFIELDSfit\n" + header("x y z", "4 4 4", "F F F", "1 1 1", "2", "1", "binary")),
            "header line 'DATAFIELDSfit' is not a PCD keyword (VERSION, FIELDS, SIZE, TYPE, COUNT, WIDTH, HEIGHT, "
            "VIEWPOINT, POINTS, DATA)");
  EXPECT_EQ(error_for("repeated", "WIDTH 5\n" + header("x y z", "4 4 4", "F F F", "1 1 1", "2", "1", "binary")),
            "the header gives WIDTH twice");
  EXPECT_EQ(error_for("encoding", header("x y z", "4 4 4", "F F F", "1 1 1", "2", "1", "binary_lzma")),
            "DATA is 'binary_lzma' (expected ascii, binary or binary_compressed)");
}

// Data that does not match its header was read anyway: short or long ascii
// lines with PCL's warnings, an ascii body under DATA binary as garbage
// floats.
TEST(PcdRead, DataThatDoesNotMatchItsHeaderIsRefused) {
  const auto dir = test::TempDir("pcd_mismatch");
  const std::string head = "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\nHEIGHT 1\n"
                           "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\n";
  const auto error_for = [&](const std::string& name, const std::string& text) { return ErrorOfText(dir, name, text); };
  EXPECT_EQ(error_for("short_line", head + "DATA ascii\n1.0 2.0 3.0\n4.0 5.0\n7.0 8.0 9.0\n"),
            "data line 2 holds 2 values, but the fields announce 3 per point");
  EXPECT_EQ(error_for("long_line", head + "DATA ascii\n1 2 3\n4 5 6 7\n7 8 9\n"),
            "data line 2 holds 4 values, but the fields announce 3 per point");
  EXPECT_EQ(error_for("extra_line", head + "DATA ascii\n1 2 3\n4 5 6\n7 8 9\n1 1 1\n"),
            "the ascii data holds more than the 3 points the header announces");
  EXPECT_EQ(error_for("text_as_binary", head + "DATA binary\n0.25 1.5 2.125\n3.5 4.75 5.25\n6 7.75 8.5\n"),
            "DATA is binary, but the data is text (an ascii body? then the header says DATA ascii)");
  // The same ascii data, well formed, reads.
  test::WriteTextFile(dir + "/good.pcd", head + "DATA ascii\n1 2 3\n4 5 6\n\n7 8 9\n");
  EXPECT_EQ(ReadPcd(dir + "/good.pcd").size(), 3u);

  // Binary data longer than the header needs: 4 points under a header of 3
  // (a WIDTH one short reads every row sheared).
  const std::string binary_head = head + "DATA binary\n";
  const std::string four_points(48, '\x01');
  EXPECT_EQ(error_for("binary_long", binary_head + four_points),
            "the data is 12 bytes longer than 3 points of 12 bytes need: WIDTH, HEIGHT or a field's SIZE or COUNT "
            "does not match it");
  // What PCL's writer leaves after the data (4096 - header bytes, as real
  // files carry) and a final newline are not data; both read.
  const std::string three_points = four_points.substr(0, 36);
  test::WriteTextFile(dir + "/padded.pcd", binary_head + three_points + std::string(4096 - binary_head.size(), '\0'));
  EXPECT_EQ(ReadPcd(dir + "/padded.pcd").size(), 3u);
  test::WriteTextFile(dir + "/newline.pcd", binary_head + three_points + "\n");
  EXPECT_EQ(ReadPcd(dir + "/newline.pcd").size(), 3u);
}

TEST(PcdRead, HandWrittenAsciiWithRgbFloatAndNan) {
  const auto dir = test::TempDir("pcd_ascii");
  // rgb packed in a float, as PCL writes it: 0x00ff8000 -> (255, 128, 0)
  float packed;
  const std::uint32_t bits = 0x00ff8000u;
  std::memcpy(&packed, &bits, 4);
  std::ostringstream text;
  text.precision(10);
  text << "VERSION .7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\nWIDTH 2\nHEIGHT 2\n"
          "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 4\nDATA ascii\n"
       << "0.1 0.2 0.3 " << packed << "\nnan nan nan " << packed << "\n1 2 3 " << packed << "\n4 5 6 "
       << packed << "\n";
  test::WriteTextFile(dir + "/hand.pcd", text.str());
  const PointCloud cloud = ReadPcd(dir + "/hand.pcd");
  EXPECT_EQ(cloud.width(), 2);
  EXPECT_EQ(cloud.height(), 2);
  EXPECT_TRUE(cloud.organized());
  EXPECT_EQ(cloud.CountValid(), 3u);
  EXPECT_FALSE(PointCloud::IsValid(cloud.positions()[1]));
  EXPECT_TRUE(cloud.positions()[3].isApprox(Eigen::Vector3f(4, 5, 6)));
  EXPECT_EQ(cloud.colors()[0], (Rgb{255, 128, 0}));
}

// --- real sensor frames ---------------------------------------------------------

TEST(PcdReal, CompressedRgbaKinectFrame) {
  PERCAS_REQUIRE_SHARED(path, "real/pcl/table_scene_mug_stereo_textured.pcd");
  const PointCloud cloud = ReadPcd(path);
  EXPECT_EQ(cloud.width(), 640);
  EXPECT_EQ(cloud.height(), 480);
  EXPECT_TRUE(cloud.has_colors());
  const auto valid = cloud.CountValid();
  EXPECT_GT(valid, 100000u);       // a stereo frame: most pixels measured...
  EXPECT_LT(valid, cloud.size());  // ...but not all: NaNs are kept in place
  double z_sum = 0;
  for (const auto& p : cloud.positions()) {
    if (PointCloud::IsValid(p)) z_sum += p.z();
  }
  const double mean_z = z_sum / static_cast<double>(valid);
  EXPECT_GT(mean_z, 0.3);
  EXPECT_LT(mean_z, 3.0);
}

TEST(PcdReal, FloatPackedRgbFrame) {
  PERCAS_REQUIRE_SHARED(path, "real/pcl/region_growing_rgb_tutorial.pcd");
  const PointCloud cloud = ReadPcd(path);
  EXPECT_EQ(cloud.size(), 640u * 480u);
  ASSERT_TRUE(cloud.has_colors());
  // The pack of green bottles stands around pixels x 330-420, y 160-280:
  // there green must dominate, while the floor at the bottom is not green.
  auto green_fraction = [&](int x0, int x1, int y0, int y1) {
    std::size_t green = 0, total = 0;
    for (int y = y0; y < y1; ++y) {
      for (int x = x0; x < x1; ++x) {
        const auto& c = cloud.colors()[static_cast<std::size_t>(y) * 640 + x];
        green += c[1] > c[0] + 20 && c[1] > c[2] + 20;
        ++total;
      }
    }
    return static_cast<double>(green) / static_cast<double>(total);
  };
  EXPECT_GT(green_fraction(330, 420, 160, 280), 0.6);
  EXPECT_LT(green_fraction(0, 640, 400, 480), 0.05);
}

TEST(PcdReal, LabelFieldOfMosd) {
  PERCAS_REQUIRE_SHARED(path, "real/mosd-learn/learn0.pcd");
  const PointCloud cloud = ReadPcd(path);
  ASSERT_TRUE(cloud.has_labels());
  std::set<std::uint32_t> objects;
  for (auto l : cloud.labels()) {
    if (l >= 10) objects.insert(l / 10);
  }
  EXPECT_GE(objects.size(), 1u);
  EXPECT_TRUE(cloud.attributes().empty());  // label is a known field, not an extra
}

TEST(PcdReal, UnorganizedBinaryWithNormalsAndCurvature) {
  PERCAS_REQUIRE_SHARED(path, "real/robosherlock-low-noise/clouds/cloud.pcd");
  const PointCloud cloud = ReadPcd(path);
  EXPECT_EQ(cloud.width(), 64641);
  EXPECT_EQ(cloud.height(), 1);
  EXPECT_FALSE(cloud.organized());
  ASSERT_TRUE(cloud.has_normals());
  ASSERT_NE(cloud.FindAttribute("curvature"), nullptr);
  std::size_t unit = 0;
  for (const auto& n : cloud.normals()) unit += n.allFinite() && std::abs(n.norm() - 1.f) < 1e-3f;
  EXPECT_GT(unit, cloud.size() * 9 / 10);
}

TEST(PcdReal, RealFrameSurvivesEveryEncoding) {
  PERCAS_REQUIRE_SHARED(path, "real/pcl/grabber_sequences/pcd/frame_20121214T142255.814212.pcd");
  const PointCloud original = ReadPcd(path);
  const auto dir = test::TempDir("pcd_real_reencode");
  for (auto encoding : {PcdEncoding::kAscii, PcdEncoding::kBinary, PcdEncoding::kBinaryCompressed}) {
    const auto copy = dir + "/copy" + std::to_string(static_cast<int>(encoding)) + ".pcd";
    WritePcd(copy, original, encoding);
    ExpectSameCloud(original, ReadPcd(copy));
  }
}

}  // namespace
}  // namespace percas

namespace percas {
namespace {

// Bit for bit, NaN payloads included: the direct reader must give exactly
// what PCL's reader gives.
void ExpectIdenticalClouds(const PointCloud& a, const PointCloud& b) {
  ASSERT_EQ(a.width(), b.width());
  ASSERT_EQ(a.height(), b.height());
  auto same_bytes = [](const auto& x, const auto& y) {
    return x.size() == y.size() && (x.empty() || std::memcmp(x.data(), y.data(), x.size() * sizeof(x[0])) == 0);
  };
  EXPECT_TRUE(same_bytes(a.positions(), b.positions()));
  EXPECT_EQ(a.has_colors(), b.has_colors());
  EXPECT_TRUE(same_bytes(a.colors(), b.colors()));
  EXPECT_EQ(a.has_normals(), b.has_normals());
  EXPECT_TRUE(same_bytes(a.normals(), b.normals()));
  EXPECT_EQ(a.has_labels(), b.has_labels());
  EXPECT_TRUE(same_bytes(a.labels(), b.labels()));
  ASSERT_EQ(a.attributes().size(), b.attributes().size());
  for (const auto& [name, values] : a.attributes()) {
    ASSERT_NE(b.FindAttribute(name), nullptr) << name;
    EXPECT_TRUE(same_bytes(values, *b.FindAttribute(name))) << name;
  }
}

TEST(PcdDirectReader, MatchesPclsReaderByteForByte) {
  const auto dir = test::TempDir("pcd_direct");
  PointCloud big(640, 480);
  auto& colors = big.EnableColors();
  for (std::size_t i = 0; i < big.size(); ++i) {
    if (i % 7 == 0) continue;  // NaN points
    big.positions()[i] = Eigen::Vector3f(0.001f * static_cast<float>(i % 640), -0.002f * static_cast<float>(i / 640),
                                         0.5f + 1e-6f * static_cast<float>(i));
    colors[i] = Rgb{static_cast<std::uint8_t>(i * 13), static_cast<std::uint8_t>(i * 7), static_cast<std::uint8_t>(i)};
  }
  int compared = 0;
  for (const PointCloud* cloud : {&big}) {
    for (auto encoding : {PcdEncoding::kBinary, PcdEncoding::kBinaryCompressed}) {
      const auto path = dir + "/cloud_" + std::to_string(compared++) + ".pcd";
      WritePcd(path, *cloud, encoding);
      ExpectIdenticalClouds(ReadPcd(path), ReadPcdWithPcl(path));
    }
  }
  const PointCloud rich = MakeRichCloud();  // colours, NaNs, normals, labels, an extra field
  for (auto encoding : {PcdEncoding::kBinary, PcdEncoding::kBinaryCompressed}) {
    const auto path = dir + "/rich_" + std::to_string(compared++) + ".pcd";
    WritePcd(path, rich, encoding);
    ExpectIdenticalClouds(ReadPcd(path), ReadPcdWithPcl(path));
    ExpectSameCloud(ReadPcd(path), rich);
  }
}

TEST(PcdDirectReader, RealFilesMatchPclsReaderByteForByte) {
  int files = 0;
  for (const char* relative : {"real/mosd-learn/learn0.pcd", "real/mosd-learn/learn33.pcd",
                               "real/pcl/table_scene_mug_stereo_textured.pcd",
                               "real/pcl/region_growing_rgb_tutorial.pcd",
                               "real/robosherlock-table/test_point_cloud_01.pcd"}) {
    const std::string path = test::SharedData(relative);
    if (path.empty()) continue;
    SCOPED_TRACE(path);
    ExpectIdenticalClouds(ReadPcd(path), ReadPcdWithPcl(path));
    ++files;
  }
  if (files == 0) GTEST_SKIP() << "no shared real PCD files";
}

TEST(PcdDirectReader, CorruptCompressedDataIsAnErrorNamingTheFile) {
  const auto dir = test::TempDir("pcd_corrupt_lzf");
  const auto path = dir + "/corrupt.pcd";
  WritePcd(path, test::MakePlaneCloud(40, 30, 1.f), PcdEncoding::kBinaryCompressed);
  std::fstream file(path, std::ios::in | std::ios::out | std::ios::binary);
  file.seekp(static_cast<std::streamoff>(DataOffset(path) + 8));
  const std::string junk(40, '\xff');  // back references before the start of the output
  file.write(junk.data(), static_cast<std::streamsize>(junk.size()));
  file.close();
  const std::string message = ErrorOf(path);
  EXPECT_EQ(message.rfind(path + ": corrupt: the binary_compressed data does not unpack", 0), 0u) << message;
}

// Random byte changes in the LZF payload: every read either gives a cloud
// of the announced size or an IoError naming the file; never a crash (run
// under ASan by PERCAS_SANITIZE=1 scripts/test.sh).
TEST(PcdDirectReader, MutatedCompressedPayloadsNeverCrash) {
  const auto dir = test::TempDir("pcd_mutated");
  const auto original = dir + "/original.pcd";
  WritePcd(original, MakeRichCloud(), PcdEncoding::kBinaryCompressed);
  const std::string bytes = test::ReadTextFile(original);
  const std::size_t payload = DataOffset(original) + 8;
  ASSERT_LT(payload, bytes.size());
  std::mt19937 rng(7);
  int clouds = 0, errors = 0;
  for (int trial = 0; trial < 300; ++trial) {
    std::string mutated = bytes;
    const int flips = 1 + static_cast<int>(rng() % 4);
    for (int f = 0; f < flips; ++f) {
      mutated[payload + rng() % (bytes.size() - payload)] = static_cast<char>(rng() & 0xff);
    }
    const auto path = dir + "/mutated.pcd";
    test::WriteTextFile(path, mutated);
    try {
      const PointCloud cloud = ReadPcd(path);
      EXPECT_EQ(cloud.size(), 35u);
      ++clouds;
    } catch (const IoError& e) {
      EXPECT_EQ(std::string(e.what()).rfind(path + ": ", 0), 0u) << e.what();
      ++errors;
    }
  }
  EXPECT_EQ(clouds + errors, 300);
  EXPECT_GT(errors, 0);
}

TEST(Lzf, DecompressesLiteralsAndOverlappingBackReferencesAndRefusesOverruns) {
  // "abc", then a back reference of length 6 at distance 3: "abcabcabc".
  const std::uint8_t stream[] = {2, 'a', 'b', 'c', (4 << 5) | 0, 2};
  std::uint8_t out[9] = {};
  ASSERT_TRUE(pcd_detail::LzfDecompress(stream, sizeof stream, out, sizeof out));
  EXPECT_EQ(std::string(reinterpret_cast<char*>(out), 9), "abcabcabc");
  std::uint8_t short_out[8] = {};
  EXPECT_FALSE(pcd_detail::LzfDecompress(stream, sizeof stream, short_out, sizeof short_out));
  const std::uint8_t before_start[] = {0, 'a', (1 << 5) | 0, 5};  // distance 6 > 1 byte written
  EXPECT_FALSE(pcd_detail::LzfDecompress(before_start, sizeof before_start, out, 4));
  const std::uint8_t cut_literal[] = {5, 'a', 'b'};
  EXPECT_FALSE(pcd_detail::LzfDecompress(cut_literal, sizeof cut_literal, out, 6));
}

}  // namespace
}  // namespace percas
