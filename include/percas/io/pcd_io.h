#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <string>

#include "percas/cas/point_cloud.h"

namespace percas {

enum class PcdEncoding { kAscii, kBinary, kBinaryCompressed };

// Reads a PCD file (ascii, binary or binary_compressed; fields x y z, rgb or
// rgba, normal_x/y/z, label, others kept as float attributes). Organized
// clouds keep width × height and NaN points. Throws IoError naming the file
// and the reason (missing xyz, truncated data, unreadable header).
// Binary and binary_compressed files whose fields all have count 1 are
// decoded by percas's own reader (a VGA frame in a few milliseconds instead
// of PCL's ~50); every other layout goes through PCL's reader. When
// `viewpoint` is given it receives the header's VIEWPOINT as
// ReadPcdViewpoint gives it, from the same single parse of the header.
PointCloud ReadPcd(const std::string& path, std::optional<Eigen::Isometry3d>* viewpoint = nullptr);

// The same through PCL's reader alone, for any layout: the reference the
// direct reader is tested against byte for byte.
PointCloud ReadPcdWithPcl(const std::string& path);

// The header's VIEWPOINT (PCL's convention: the sensor's pose in the
// frame the points are given in, "tx ty tz qw qx qy qz"), or nullopt when
// it is absent, the identity or unreadable.
std::optional<Eigen::Isometry3d> ReadPcdViewpoint(const std::string& path);

// Writes positions, colours (as rgb), normals and labels.
void WritePcd(const std::string& path, const PointCloud& cloud, PcdEncoding encoding);

}  // namespace percas
