#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "percas/cas/point_cloud.h"

namespace percas::pcd_detail {

// One PCD field as both readers see it: type 'F', 'U' or 'I' (anything
// else decodes as NaN), size in bytes, count, and its offset within a
// point's record.
struct FieldLayout {
  std::string name;
  int size = 0;
  char type = 'F';
  int count = 1;
  std::size_t offset = 0;
};

// Resource policy: the most points a PCD file may announce (50 M points is
// 0.9 GB as a cloud); a header above it is refused before any allocation.
inline constexpr std::uint64_t kMaxPcdPoints = 50'000'000;
// And the most values one field may hold per point (COUNT; VFH has 308).
inline constexpr std::uint64_t kMaxPcdFieldCount = 100'000;

// A header CheckPcdHeader accepted: one parse serves both readers and the
// VIEWPOINT.
struct PcdHeader {
  std::vector<FieldLayout> fields;  // with their offsets in a point's record
  std::uint64_t width = 0;
  std::uint64_t height = 0;
  std::string encoding;             // ascii, binary or binary_compressed
  std::size_t data_offset = 0;      // first byte after the DATA line
  std::size_t point_step = 0;       // bytes per point record
  std::vector<std::string> viewpoint;  // VIEWPOINT's values as written; empty when absent
};

// Checks everything a PCD header announces against itself and the file's
// size before either reader allocates or decodes anything: FIELDS, SIZE,
// TYPE and COUNT agree and hold sane values, WIDTH × HEIGHT (and POINTS)
// are positive and within kMaxPcdPoints, DATA is a known encoding, and
// binary (or compressed) data fits the file. Throws IoError naming the
// file, the key and the value.
PcdHeader CheckPcdHeader(const std::string& path, std::uintmax_t file_size);

// VIEWPOINT "tx ty tz qw qx qy qz" as the sensor's pose, or nullopt when
// absent, the identity or unreadable.
std::optional<Eigen::Isometry3d> ViewpointPose(const std::vector<std::string>& values);

// One field value of any PCD type, as double (NaN for an unknown type).
double DecodeField(const std::uint8_t* p, const FieldLayout& field);

// The cloud from point-major records (PCL's reader and the direct reader
// both end here): x y z (which must be among the fields), rgb or rgba
// packed 0xAARRGGBB in 4 bytes, normal_x/y/z, label, every other field of
// count 1 (not starting with '_') as a float attribute.
PointCloud CloudFromRecords(int width, int height, const std::uint8_t* data, std::size_t point_step,
                            const std::vector<FieldLayout>& fields);

// Reads binary and binary_compressed PCD files whose fields all have count
// 1 (what sensors and PCL's writers produce), giving the same cloud as the
// PCL path of ReadPcd. nullopt for any other layout, or data it does not
// take: the PCL path then reads the file or names what is wrong. Throws
// IoError only for compressed data that does not unpack.
std::optional<PointCloud> ReadPcdDirect(const std::string& path, const PcdHeader& header);

// LZF (liblzf's format, as PCL writes binary_compressed data). False when
// the input is corrupt or does not fill the output exactly; never reads or
// writes out of bounds.
bool LzfDecompress(const std::uint8_t* in, std::size_t in_size, std::uint8_t* out, std::size_t out_size);

}  // namespace percas::pcd_detail
