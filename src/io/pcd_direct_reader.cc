// A direct reader for the PCD layouts sensors and PCL's own writers produce
// (binary and binary_compressed, every field of count 1). PCL's reader
// takes ~50 ms for a VGA frame, most of it in generic per-field copying;
// this one decodes the same file in a few milliseconds, on the prefetch
// thread that feeds the annotators. Other layouts return nullopt and go
// through PCL (pcd_io.cc). Everything the header announces is checked
// against the file's size before anything is allocated.
#include "pcd_direct_reader.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <vector>

#include "percas/error.h"

namespace percas::pcd_detail {
namespace {

// The header's lines up to DATA, by keyword (the last of a repeated
// keyword counts), and where the data starts; nullopt when there is no
// DATA line within the first 64 kB.
struct HeaderLines {
  std::map<std::string, std::vector<std::string>> values;
  std::vector<std::string> keys;  // in file order, repeats included
  std::size_t data_offset = 0;  // first byte after the DATA line
};

std::optional<HeaderLines> ReadHeaderLines(std::istream& in) {
  HeaderLines h;
  std::string line;
  std::size_t consumed = 0;
  while (std::getline(in, line)) {
    consumed += line.size() + 1;
    if (consumed > 64 * 1024) return std::nullopt;  // not a header we know
    if (line.empty() || line[0] == '#') continue;
    std::istringstream words(line);
    std::string key;
    if (!(words >> key)) continue;
    std::vector<std::string> values;
    for (std::string w; words >> w;) values.push_back(w);
    h.values[key] = std::move(values);
    h.keys.push_back(key);
    if (key == "DATA") {
      h.data_offset = consumed;
      return h;
    }
  }
  return std::nullopt;
}

// A header number: digits only (no sign, no exponent), at most `max`.
std::optional<std::uint64_t> HeaderNumber(const std::string& text, std::uint64_t max) {
  if (text.empty() || text.size() > 19 || text.find_first_not_of("0123456789") != std::string::npos) {
    return std::nullopt;
  }
  const std::uint64_t value = std::stoull(text);
  if (value > max) return std::nullopt;
  return value;
}

}  // namespace

PcdHeader CheckPcdHeader(const std::string& path, std::uintmax_t file_size) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path + ": cannot open the PCD file");
  const auto lines = ReadHeaderLines(in);
  const auto fail = [&](const std::string& why) { throw IoError(path + ": " + why); };
  if (!lines) {
    in.clear();
    in.seekg(0);
    std::string head(64 * 1024, '\0');
    in.read(head.data(), static_cast<std::streamsize>(head.size()));
    head.resize(static_cast<std::size_t>(in.gcount()));
    if (head.find("FIELDS") == std::string::npos && head.find("COLUMNS") == std::string::npos) {
      fail("not a PCD file (no FIELDS in the header)");
    }
    fail("not a PCD file (no DATA line within the first 64 kB)");
  }
  const auto get = [&](const char* key) {
    const auto it = lines->values.find(key);
    return it == lines->values.end() ? std::vector<std::string>{} : it->second;
  };
  // PCL matches keywords by prefix ("DATAFIELDS" is a DATA line) and reads
  // their values unchecked (std::out_of_range from PCL, found by
  // fuzz/pcd_fuzz.cc); percas takes the last of a repeated one. Only the
  // format's keywords, each once, leave no room for the two to disagree.
  static const std::set<std::string> kKeywords = {"VERSION", "FIELDS", "COLUMNS", "SIZE",   "TYPE", "COUNT",
                                                  "WIDTH",   "HEIGHT", "VIEWPOINT", "POINTS", "DATA"};
  std::set<std::string> seen;
  for (const auto& key : lines->keys) {
    if (!kKeywords.count(key)) {
      fail("header line '" + key.substr(0, 40) +
           "' is not a PCD keyword (VERSION, FIELDS, SIZE, TYPE, COUNT, WIDTH, HEIGHT, VIEWPOINT, POINTS, DATA)");
    }
    if (!seen.insert(key).second) fail("the header gives " + key + " twice");
  }
  std::vector<std::string> names = get("FIELDS");
  if (names.empty()) names = get("COLUMNS");
  if (names.empty()) fail("not a PCD file (no FIELDS in the header)");
  const auto sizes = get("SIZE"), types = get("TYPE"), counts = get("COUNT");
  const auto list_length = [&](const char* key, const std::vector<std::string>& values, bool optional) {
    if (optional && values.empty()) return;
    if (values.size() != names.size()) {
      fail(std::string(key) + " lists " + std::to_string(values.size()) + " values for " +
           std::to_string(names.size()) + " FIELDS");
    }
  };
  list_length("SIZE", sizes, false);
  list_length("TYPE", types, false);
  list_length("COUNT", counts, true);
  PcdHeader header;
  std::uint64_t point_step = 0, values_per_point = 0;
  for (std::size_t k = 0; k < names.size(); ++k) {
    const std::string field = "field '" + names[k] + "'";
    const auto size = HeaderNumber(sizes[k], 8);
    if (!size || (*size != 1 && *size != 2 && *size != 4 && *size != 8)) {
      fail("SIZE of " + field + " is '" + sizes[k] + "' (expected 1, 2, 4 or 8 bytes)");
    }
    if (types[k] != "F" && types[k] != "I" && types[k] != "U") {
      fail("TYPE of " + field + " is '" + types[k] + "' (expected F, I or U)");
    }
    if (types[k] == "F" && *size != 4 && *size != 8) {
      fail(field + " is TYPE F of SIZE " + sizes[k] + " (a float has 4 or 8 bytes)");
    }
    std::uint64_t count = 1;
    if (!counts.empty()) {
      const auto parsed = HeaderNumber(counts[k], kMaxPcdFieldCount);
      if (!parsed || *parsed == 0) {
        fail("COUNT of " + field + " is '" + counts[k] + "' (expected 1 to " + std::to_string(kMaxPcdFieldCount) + ")");
      }
      count = *parsed;
    }
    FieldLayout layout;
    layout.name = names[k];
    layout.size = static_cast<int>(*size);
    layout.type = types[k][0];
    layout.count = static_cast<int>(count);
    layout.offset = static_cast<std::size_t>(point_step);
    header.fields.push_back(std::move(layout));
    point_step += *size * count;
    values_per_point += count;
  }
  const auto dimension = [&](const char* key, bool required) -> std::uint64_t {
    const auto values = get(key);
    if (values.empty() && !required) return 1;
    const auto parsed = values.size() == 1 ? HeaderNumber(values[0], kMaxPcdPoints) : std::nullopt;
    if (parsed && *parsed == 0) fail("the PCD header announces no points");
    if (!parsed) {
      fail(std::string(key) + " is '" + (values.empty() ? std::string() : values[0]) + "' (expected 1 to " +
           std::to_string(kMaxPcdPoints) + ")");
    }
    return *parsed;
  };
  const std::uint64_t width = dimension("WIDTH", true), height = dimension("HEIGHT", false);
  const std::uint64_t points = width * height;  // each at most kMaxPcdPoints: no overflow
  if (points > kMaxPcdPoints) {
    fail("WIDTH x HEIGHT = " + std::to_string(width) + " x " + std::to_string(height) + " = " +
         std::to_string(points) + " points, above the limit of " + std::to_string(kMaxPcdPoints));
  }
  if (const auto announced = get("POINTS"); !announced.empty()) {
    if (announced.size() != 1 || HeaderNumber(announced[0], kMaxPcdPoints) != points) {
      fail("POINTS is '" + announced[0] + "' but WIDTH x HEIGHT is " + std::to_string(points));
    }
  }
  const auto data = get("DATA");
  const std::string encoding = data.size() == 1 ? data[0] : std::string();
  const std::uintmax_t after_header = file_size > lines->data_offset ? file_size - lines->data_offset : 0;
  if (encoding == "binary") {
    const std::uint64_t bytes = points * point_step;
    if (bytes > after_header) {
      fail("truncated: the header announces " + std::to_string(points) + " points (" + std::to_string(bytes) +
           " bytes of binary data) but only " + std::to_string(after_header) + " bytes follow it");
    }
    // PCL's writer pads the file to a whole page after the data (real files
    // carry 4096 - header bytes); any other excess means the header does not
    // describe the data (a wrong WIDTH reads as sheared rows), unless it is
    // less than a point (a final newline).
    const std::uint64_t excess = after_header - bytes;
    const bool page_padding = excess < 65536 && (lines->data_offset + excess) % 4096 == 0;
    if (excess >= point_step && !page_padding) {
      fail("the data is " + std::to_string(excess) + " bytes longer than " + std::to_string(points) +
           " points of " + std::to_string(point_step) +
           " bytes need: WIDTH, HEIGHT or a field's SIZE or COUNT does not match it");
    }
    // Text where binary floats should be: an ascii body under DATA binary.
    in.clear();
    in.seekg(static_cast<std::streamoff>(lines->data_offset));
    char sample[64];
    in.read(sample, static_cast<std::streamsize>(std::min<std::uintmax_t>(sizeof sample, after_header)));
    const auto got = static_cast<std::size_t>(in.gcount());
    const bool text = got >= 16 && std::all_of(sample, sample + got, [](char c) {
                        return (c >= '0' && c <= '9') || c == ' ' || c == '.' || c == '-' || c == '+' || c == 'e' ||
                               c == 'E' || c == '\n' || c == '\r' || c == '\t' || c == 'n' || c == 'a';
                      }) && std::memchr(sample, '\n', got) != nullptr;
    if (text) fail("DATA is binary, but the data is text (an ascii body? then the header says DATA ascii)");
  } else if (encoding == "ascii") {
    // Every value takes at least one character and a separator.
    if (2 * points * values_per_point - 1 > after_header) {
      fail("truncated: the header announces " + std::to_string(points) + " points of " +
           std::to_string(values_per_point) + " values but only " + std::to_string(after_header) +
           " bytes of ascii data follow it");
    }
    // One point per line, each with every value the fields announce: PCL
    // only warns about short or long lines and reads on.
    in.clear();
    in.seekg(static_cast<std::streamoff>(lines->data_offset));
    std::uint64_t read_points = 0, line_number = 0;
    for (std::string line; std::getline(in, line);) {
      ++line_number;
      std::uint64_t values = 0;
      bool in_value = false;
      for (const char c : line) {
        const bool space = c == ' ' || c == '\t' || c == '\r';
        if (!space && !in_value) ++values;
        in_value = !space;
      }
      if (values == 0) continue;
      if (values != values_per_point) {
        fail("data line " + std::to_string(line_number) + " holds " + std::to_string(values) +
             " values, but the fields announce " + std::to_string(values_per_point) + " per point");
      }
      if (++read_points > points) {
        fail("the ascii data holds more than the " + std::to_string(points) + " points the header announces");
      }
    }
    if (read_points < points) {
      fail("truncated: the ascii data holds " + std::to_string(read_points) + " of the " + std::to_string(points) +
           " points the header announces");
    }
  } else if (encoding == "binary_compressed") {
    // uint32 compressed size, uint32 uncompressed size, then the LZF data.
    std::uint32_t block[2] = {0, 0};
    in.clear();
    in.seekg(static_cast<std::streamoff>(lines->data_offset));
    if (after_header < sizeof block || !in.read(reinterpret_cast<char*>(block), sizeof block)) {
      fail("truncated: the compressed data block is missing");
    }
    if (std::uintmax_t{block[0]} > after_header - sizeof block) {
      fail("truncated: the compressed block announces " + std::to_string(block[0]) + " bytes but only " +
           std::to_string(after_header - sizeof block) + " follow it");
    }
    if (block[1] != points * point_step) {
      fail("corrupt: the compressed block unpacks to " + std::to_string(block[1]) +
           " bytes but the header's fields need " + std::to_string(points * point_step));
    }
  } else {
    fail("DATA is '" + encoding + "' (expected ascii, binary or binary_compressed)");
  }
  header.width = width;
  header.height = height;
  header.encoding = encoding;
  header.data_offset = lines->data_offset;
  header.point_step = static_cast<std::size_t>(point_step);
  header.viewpoint = get("VIEWPOINT");
  return header;
}

double DecodeField(const std::uint8_t* p, const FieldLayout& f) {
  auto as = [p](auto value) {
    std::memcpy(&value, p, sizeof value);
    return static_cast<double>(value);
  };
  switch (f.type) {
    case 'F':
      if (f.size == 4) return as(float{});
      if (f.size == 8) return as(double{});
      break;
    case 'U':
      if (f.size == 1) return as(std::uint8_t{});
      if (f.size == 2) return as(std::uint16_t{});
      if (f.size == 4) return as(std::uint32_t{});
      break;
    case 'I':
      if (f.size == 1) return as(std::int8_t{});
      if (f.size == 2) return as(std::int16_t{});
      if (f.size == 4) return as(std::int32_t{});
      break;
    default:
      break;
  }
  return std::numeric_limits<double>::quiet_NaN();
}

PointCloud CloudFromRecords(int width, int height, const std::uint8_t* data, std::size_t point_step,
                            const std::vector<FieldLayout>& fields) {
  auto find = [&](const char* name) -> const FieldLayout* {
    for (const auto& f : fields) {
      if (f.name == name) return &f;
    }
    return nullptr;
  };
  const FieldLayout* fx = find("x");
  const FieldLayout* fy = find("y");
  const FieldLayout* fz = find("z");
  PointCloud cloud(width, height);
  const std::size_t n = cloud.size();
  auto at = [&](std::size_t i, const FieldLayout& f) { return data + i * point_step + f.offset; };
  auto& positions = cloud.positions();
  const bool float_xyz = fx->type == 'F' && fx->size == 4 && fy->type == 'F' && fy->size == 4 && fz->type == 'F' &&
                         fz->size == 4;
  for (std::size_t i = 0; i < n; ++i) {
    if (float_xyz) {  // the same values as through DecodeField, without the detour through double
      float v[3];
      std::memcpy(&v[0], at(i, *fx), 4);
      std::memcpy(&v[1], at(i, *fy), 4);
      std::memcpy(&v[2], at(i, *fz), 4);
      positions[i] = Eigen::Vector3f(v[0], v[1], v[2]);
    } else {
      positions[i] = Eigen::Vector3f(static_cast<float>(DecodeField(at(i, *fx), *fx)),
                                     static_cast<float>(DecodeField(at(i, *fy), *fy)),
                                     static_cast<float>(DecodeField(at(i, *fz), *fz)));
    }
  }
  std::vector<std::string> used{"x", "y", "z"};
  const FieldLayout* frgb = find("rgb");
  if (!frgb) frgb = find("rgba");
  if (frgb && frgb->size == 4 && (frgb->type == 'F' || frgb->type == 'U' || frgb->type == 'I')) {
    used.push_back(frgb->name);
    auto& colors = cloud.EnableColors();
    for (std::size_t i = 0; i < n; ++i) {
      std::uint32_t packed;  // PCL packs 0xAARRGGBB, also when the field is declared float
      std::memcpy(&packed, at(i, *frgb), 4);
      colors[i] = Rgb{static_cast<std::uint8_t>((packed >> 16) & 0xff), static_cast<std::uint8_t>((packed >> 8) & 0xff),
                      static_cast<std::uint8_t>(packed & 0xff)};
    }
  }
  const FieldLayout* nx = find("normal_x");
  const FieldLayout* ny = find("normal_y");
  const FieldLayout* nz = find("normal_z");
  if (nx && ny && nz) {
    used.insert(used.end(), {"normal_x", "normal_y", "normal_z"});
    auto& normals = cloud.EnableNormals();
    for (std::size_t i = 0; i < n; ++i) {
      normals[i] = Eigen::Vector3f(static_cast<float>(DecodeField(at(i, *nx), *nx)),
                                   static_cast<float>(DecodeField(at(i, *ny), *ny)),
                                   static_cast<float>(DecodeField(at(i, *nz), *nz)));
    }
  }
  if (const FieldLayout* fl = find("label")) {
    used.push_back("label");
    auto& labels = cloud.EnableLabels();
    for (std::size_t i = 0; i < n; ++i) {
      const double v = DecodeField(at(i, *fl), *fl);
      labels[i] = v >= 0 && std::isfinite(v) ? static_cast<std::uint32_t>(v) : 0u;
    }
  }
  for (const auto& f : fields) {
    if (std::find(used.begin(), used.end(), f.name) != used.end() || f.name.empty() || f.name[0] == '_' ||
        f.count != 1) {
      continue;
    }
    auto& values = cloud.Attribute(f.name);
    for (std::size_t i = 0; i < n; ++i) values[i] = static_cast<float>(DecodeField(at(i, f), f));
  }
  return cloud;
}

bool LzfDecompress(const std::uint8_t* in, std::size_t in_size, std::uint8_t* out, std::size_t out_size) {
  const std::uint8_t* ip = in;
  const std::uint8_t* const in_end = in + in_size;
  std::uint8_t* op = out;
  std::uint8_t* const out_end = out + out_size;
  while (ip < in_end) {
    std::size_t ctrl = *ip++;
    if (ctrl < 32) {  // a run of ctrl + 1 literal bytes
      ++ctrl;
      if (static_cast<std::size_t>(out_end - op) < ctrl || static_cast<std::size_t>(in_end - ip) < ctrl) return false;
      std::memcpy(op, ip, ctrl);
      op += ctrl;
      ip += ctrl;
    } else {  // a back reference: length, then distance
      std::size_t length = ctrl >> 5;
      if (length == 7) {
        if (ip >= in_end) return false;
        length += *ip++;
      }
      if (ip >= in_end) return false;
      const std::size_t distance = ((ctrl & 0x1f) << 8) + *ip++ + 1;
      length += 2;
      if (distance > static_cast<std::size_t>(op - out) || static_cast<std::size_t>(out_end - op) < length) return false;
      const std::uint8_t* ref = op - distance;
      for (std::size_t k = 0; k < length; ++k) *op++ = *ref++;  // may overlap: byte by byte
    }
  }
  return op == out_end;
}

std::optional<PointCloud> ReadPcdDirect(const std::string& path, const PcdHeader& h) {
  if (h.encoding != "binary" && h.encoding != "binary_compressed") return std::nullopt;
  for (const auto& f : h.fields) {
    const bool known = (f.type == 'F' && (f.size == 4 || f.size == 8)) ||
                       ((f.type == 'U' || f.type == 'I') && (f.size == 1 || f.size == 2 || f.size == 4));
    if (!known || f.count != 1) return std::nullopt;
  }
  auto has = [&](const char* name) {
    return std::any_of(h.fields.begin(), h.fields.end(), [&](const FieldLayout& f) { return f.name == name; });
  };
  if (!has("x") || !has("y") || !has("z")) return std::nullopt;  // PCL's path names the missing fields
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path + ": cannot open the PCD file");
  const std::uint64_t points = h.width * h.height;
  const std::uint64_t raw_bytes = points * h.point_step;
  std::vector<std::uint8_t> raw;
  // CheckPcdHeader has matched the sizes below against the file.
  if (h.encoding == "binary") {
    raw.resize(raw_bytes);
    in.seekg(static_cast<std::streamoff>(h.data_offset));
    if (!in.read(reinterpret_cast<char*>(raw.data()), static_cast<std::streamsize>(raw_bytes))) return std::nullopt;
  } else {
    std::uint32_t sizes[2] = {0, 0};
    in.seekg(static_cast<std::streamoff>(h.data_offset));
    if (!in.read(reinterpret_cast<char*>(sizes), sizeof sizes)) return std::nullopt;
    if (sizes[1] != raw_bytes) return std::nullopt;
    std::vector<std::uint8_t> packed(sizes[0]);
    if (!in.read(reinterpret_cast<char*>(packed.data()), static_cast<std::streamsize>(packed.size()))) {
      return std::nullopt;
    }
    // Unpacked, the data is field-major: every point's first field, then
    // every point's second field, and so on.
    std::vector<std::uint8_t> fields(raw_bytes);
    if (!LzfDecompress(packed.data(), packed.size(), fields.data(), fields.size())) {
      throw IoError(path + ": corrupt: the binary_compressed data does not unpack (LZF) to the " +
                    std::to_string(raw_bytes) + " bytes the header's fields need");
    }
    raw.resize(raw_bytes);
    std::size_t block = 0;
    for (const auto& f : h.fields) {
      const std::uint8_t* src = fields.data() + block * points;
      for (std::uint64_t i = 0; i < points; ++i) {
        std::memcpy(raw.data() + i * h.point_step + f.offset, src + i * static_cast<std::size_t>(f.size),
                    static_cast<std::size_t>(f.size));
      }
      block += static_cast<std::size_t>(f.size);
    }
  }

  return CloudFromRecords(static_cast<int>(h.width), static_cast<int>(h.height), raw.data(), h.point_step, h.fields);
}

}  // namespace percas::pcd_detail

namespace percas {

std::optional<Eigen::Isometry3d> ReadPcdViewpoint(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  const auto lines = pcd_detail::ReadHeaderLines(in);
  if (!lines) return std::nullopt;
  const auto it = lines->values.find("VIEWPOINT");
  if (it == lines->values.end()) return std::nullopt;
  return pcd_detail::ViewpointPose(it->second);
}

}  // namespace percas

namespace percas::pcd_detail {

std::optional<Eigen::Isometry3d> ViewpointPose(const std::vector<std::string>& values) {
  if (values.size() != 7) return std::nullopt;
  double v[7];
  try {
    for (std::size_t k = 0; k < 7; ++k) v[k] = std::stod(values[k]);
  } catch (const std::exception&) {
    return std::nullopt;
  }
  const Eigen::Quaterniond q(v[3], v[4], v[5], v[6]);
  if (!(q.norm() > 1e-9) || !std::isfinite(q.norm()) || !Eigen::Vector3d(v[0], v[1], v[2]).allFinite()) {
    return std::nullopt;
  }
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = q.normalized().toRotationMatrix();
  pose.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
  if (pose.isApprox(Eigen::Isometry3d::Identity(), 1e-9)) return std::nullopt;
  return pose;
}

}  // namespace percas::pcd_detail
