// The only translation unit that includes PCL headers: PCL's io is the
// reference PCD implementation (all three encodings, LZF), but its types stay
// out of the CAS so that annotator builds do not pay for its headers.
#include "percas/io/pcd_io.h"

#include <pcl/PCLPointCloud2.h>
#include <pcl/console/print.h>
#include <pcl/io/pcd_io.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "pcd_direct_reader.h"
#include "percas/error.h"

namespace percas {
namespace {

const pcl::PCLPointField* FindField(const pcl::PCLPointCloud2& cloud, const std::string& name) {
  for (const auto& f : cloud.fields) {
    if (f.name == name) return &f;
  }
  return nullptr;
}

// PCL's field description in the form the shared decoder takes.
pcd_detail::FieldLayout LayoutOf(const pcl::PCLPointField& f) {
  pcd_detail::FieldLayout layout;
  layout.name = f.name;
  layout.count = static_cast<int>(f.count);
  layout.offset = f.offset;
  switch (f.datatype) {
    case pcl::PCLPointField::INT8: layout.type = 'I', layout.size = 1; break;
    case pcl::PCLPointField::UINT8: layout.type = 'U', layout.size = 1; break;
    case pcl::PCLPointField::INT16: layout.type = 'I', layout.size = 2; break;
    case pcl::PCLPointField::UINT16: layout.type = 'U', layout.size = 2; break;
    case pcl::PCLPointField::INT32: layout.type = 'I', layout.size = 4; break;
    case pcl::PCLPointField::UINT32: layout.type = 'U', layout.size = 4; break;
    case pcl::PCLPointField::FLOAT32: layout.type = 'F', layout.size = 4; break;
    case pcl::PCLPointField::FLOAT64: layout.type = 'F', layout.size = 8; break;
    default: layout.type = '?', layout.size = 0; break;  // decodes as NaN
  }
  return layout;
}

// The file's size, or IoError when it is missing or empty.
std::uintmax_t SizeOfPcdFile(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw IoError(path + ": no such PCD file");
  }
  const auto file_size = std::filesystem::file_size(path, ec);
  if (file_size == 0) throw IoError(path + ": the file is empty");
  return file_size;
}

// PCL's reader prints its doubts ("no HEIGHT given, setting to 1") to
// stderr between a run's progress lines; percas has checked the header
// already and reports what matters in its own errors. The annotators'
// PCL bridge does the same for PCL's algorithms.
void QuietPclConsole() {
  static const bool quiet = [] {
    pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
    return true;
  }();
  static_cast<void>(quiet);
}

// The header has passed CheckPcdHeader: PCL's read() crashes or reads past
// the end on the files that check refuses, instead of failing.
PointCloud ReadWithPcl(const std::string& path, const pcd_detail::PcdHeader& header) {
  QuietPclConsole();
  pcl::PCDReader reader;
  Eigen::Vector4f origin;
  Eigen::Quaternionf orientation;
  int version = 0;
  pcl::PCLPointCloud2 blob;
  int read_status = -1;
  try {
    read_status = reader.read(path, blob, origin, orientation, version);
  } catch (const std::exception& e) {
    throw IoError(path + ": the point data cannot be read (PCL's reader: " + e.what() + ")");
  }
  if (read_status < 0) {
    throw IoError(path + ": the " + header.encoding +
                  " point data cannot be read (truncated or corrupt; PCL's reader gave up)");
  }

  if (!FindField(blob, "x") || !FindField(blob, "y") || !FindField(blob, "z")) {
    throw IoError(path + ": the cloud has no x, y, z fields");
  }
  std::vector<pcd_detail::FieldLayout> fields;
  for (const auto& f : blob.fields) fields.push_back(LayoutOf(f));
  return pcd_detail::CloudFromRecords(static_cast<int>(blob.width), static_cast<int>(blob.height), blob.data.data(),
                                      blob.point_step, fields);
}

}  // namespace

PointCloud ReadPcd(const std::string& path, std::optional<Eigen::Isometry3d>* viewpoint) {
  const pcd_detail::PcdHeader header = pcd_detail::CheckPcdHeader(path, SizeOfPcdFile(path));
  if (viewpoint) *viewpoint = pcd_detail::ViewpointPose(header.viewpoint);
  if (auto direct = pcd_detail::ReadPcdDirect(path, header)) return std::move(*direct);
  return ReadWithPcl(path, header);
}

PointCloud ReadPcdWithPcl(const std::string& path) {
  return ReadWithPcl(path, pcd_detail::CheckPcdHeader(path, SizeOfPcdFile(path)));
}

void WritePcd(const std::string& path, const PointCloud& cloud, PcdEncoding encoding) {
  pcl::PCLPointCloud2 blob;
  blob.width = static_cast<std::uint32_t>(cloud.width());
  blob.height = static_cast<std::uint32_t>(cloud.height());
  blob.is_dense = cloud.CountValid() == cloud.size();
  auto add_field = [&](const std::string& name, std::uint8_t datatype) {
    pcl::PCLPointField f;
    f.name = name;
    f.offset = blob.point_step;
    f.datatype = datatype;
    f.count = 1;
    blob.fields.push_back(f);
    blob.point_step += 4;
  };
  for (const char* name : {"x", "y", "z"}) add_field(name, pcl::PCLPointField::FLOAT32);
  if (cloud.has_colors()) add_field("rgba", pcl::PCLPointField::UINT32);
  if (cloud.has_normals()) {
    for (const char* name : {"normal_x", "normal_y", "normal_z"}) {
      add_field(name, pcl::PCLPointField::FLOAT32);
    }
  }
  if (cloud.has_labels()) add_field("label", pcl::PCLPointField::UINT32);
  for (const auto& [name, values] : cloud.attributes()) add_field(name, pcl::PCLPointField::FLOAT32);
  blob.row_step = blob.point_step * blob.width;
  blob.data.resize(static_cast<std::size_t>(blob.point_step) * cloud.size());

  for (std::size_t i = 0; i < cloud.size(); ++i) {
    std::uint8_t* p = blob.data.data() + i * blob.point_step;
    std::memcpy(p, cloud.positions()[i].data(), 12);
    p += 12;
    if (cloud.has_colors()) {
      const auto& c = cloud.colors()[i];
      const std::uint32_t packed = 0xff000000u | (std::uint32_t{c[0]} << 16) |
                                   (std::uint32_t{c[1]} << 8) | std::uint32_t{c[2]};
      std::memcpy(p, &packed, 4);
      p += 4;
    }
    if (cloud.has_normals()) {
      std::memcpy(p, cloud.normals()[i].data(), 12);
      p += 12;
    }
    if (cloud.has_labels()) {
      std::memcpy(p, &cloud.labels()[i], 4);
      p += 4;
    }
    for (const auto& [name, values] : cloud.attributes()) {
      std::memcpy(p, &values[i], 4);
      p += 4;
    }
  }

  pcl::PCDWriter writer;
  int rc = 0;
  switch (encoding) {
    case PcdEncoding::kAscii: rc = writer.writeASCII(path, blob); break;
    case PcdEncoding::kBinary: rc = writer.writeBinary(path, blob); break;
    case PcdEncoding::kBinaryCompressed: rc = writer.writeBinaryCompressed(path, blob); break;
  }
  if (rc != 0) throw IoError(path + ": cannot write the PCD file");
}

}  // namespace percas
