#include "model_io.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <numeric>
#include <random>
#include <set>
#include <sstream>
#include <tuple>

#include "percas/error.h"
#include "percas/io/file_limits.h"
#include "percas/io/obj_io.h"
#include "percas/io/pcd_io.h"
#include "percas/memory/scene_codec.h"
#include "percas/types/feature_structure.h"
#include "percas/types/numeric_array.h"
#include "point_grid.h"

namespace percas::annotators::psorr {

namespace {

// One model of a library file.
struct PsorrModel : FeatureStructureOf<PsorrModel> {
  static constexpr std::string_view kTypeName = "percas.PsorrModel";
  static constexpr int kTypeVersion = 1;
  static constexpr std::string_view kTypeDoc = "A PSORR model: its name and oriented surface points (model frame).";
  std::string name;
  NumericArray points;
  NumericArray normals;
  void Serialize(FeatureVisitor& v) {
    v("name", name, "model name");
    v("points", points, "float32 [n, 3] surface points, metres, model frame");
    v("normals", normals, "float32 [n, 3] unit outward normals");
  }
};

NumericArray Pack(const std::vector<Eigen::Vector3d>& v) {
  std::vector<float> flat;
  flat.reserve(v.size() * 3);
  for (const auto& p : v) flat.insert(flat.end(), {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())});
  return NumericArray::FromVector(flat, {static_cast<std::int64_t>(v.size()), 3});
}

std::vector<Eigen::Vector3d> Unpack(const NumericArray& a, const std::string& where) {
  if (a.dtype() != ScalarType::kFloat32 || a.shape().size() != 2 || a.shape()[1] != 3) {
    throw Error(where + ": expected float32 [n, 3]");
  }
  const float* d = a.data<float>();
  std::vector<Eigen::Vector3d> out(static_cast<std::size_t>(a.shape()[0]));
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = Eigen::Vector3d(d[3 * i], d[3 * i + 1], d[3 * i + 2]);
  return out;
}

}  // namespace

namespace {

// Models are objects in metres. A model in millimetres is 1000 times too
// large: its sampling a million times too dense (gigabytes), its grid cells
// beyond what an int indexes. Say so.
void CheckExtent(const char* what, double across) {
  if (across > kMaxModelExtent) {
    char text[200];
    std::snprintf(text, sizeof text,
                  "the %s is %.4g m across; models are objects in metres, at most %.3g m (one in millimetres needs "
                  "scaling by 0.001)",
                  what, across, kMaxModelExtent);
    throw Error(text);
  }
}

double AcrossOf(const std::vector<Eigen::Vector3d>& points) {
  Eigen::Vector3d low = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), high = -low;
  for (const auto& p : points) {
    if (!p.allFinite()) continue;
    low = low.cwiseMin(p);
    high = high.cwiseMax(p);
  }
  return points.empty() || !(high.array() >= low.array()).all() ? 0.0 : (high - low).norm();
}

}  // namespace

OrientedPointSet SampleObjMesh(const std::string& path, double spacing, std::uint64_t seed) {
  const TriangleMesh mesh = ReadObj(path);
  try {
    return SampleMesh(mesh, spacing, seed);
  } catch (const Error& e) {
    throw IoError(path + ": " + e.what());
  }
}

OrientedPointSet SampleMesh(const TriangleMesh& mesh, double spacing, std::uint64_t seed) {
  const auto& vertices = mesh.vertices;
  const auto& triangles = mesh.triangles;
  if (triangles.empty()) throw Error("the mesh has no triangles");
  std::vector<double> cumulative;
  double total = 0;
  for (const auto& t : triangles) {
    total += 0.5 * (vertices[static_cast<std::size_t>(t[1])] - vertices[static_cast<std::size_t>(t[0])])
                       .cross(vertices[static_cast<std::size_t>(t[2])] - vertices[static_cast<std::size_t>(t[0])])
                       .norm();
    cumulative.push_back(total);
  }
  // Models are objects in metres. A mesh in millimetres is 1000 times too
  // large and its sampling a million times too dense (gigabytes): say so.
  Eigen::Vector3d low = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), high = -low;
  for (const auto& t : triangles) {
    for (int k = 0; k < 3; ++k) {
      low = low.cwiseMin(vertices[static_cast<std::size_t>(t[k])]);
      high = high.cwiseMax(vertices[static_cast<std::size_t>(t[k])]);
    }
  }
  CheckExtent("mesh", (high - low).norm());
  const double wanted = total / (spacing * spacing);
  if (wanted > static_cast<double>(kMaxModelSamples)) {
    char text[200];
    std::snprintf(text, sizeof text,
                  "sampling its %.4g m² every %.4g m needs %.3g points (the limit is %zu): use a coarser spacing",
                  total, spacing, wanted, kMaxModelSamples);
    throw Error(text);
  }
  const std::size_t count = static_cast<std::size_t>(std::max(100.0, wanted));
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(0, 1);
  OrientedPointSet out;
  for (std::size_t k = 0; k < count; ++k) {
    const auto at = std::lower_bound(cumulative.begin(), cumulative.end(), uni(rng) * total) - cumulative.begin();
    const auto& t = triangles[static_cast<std::size_t>(std::min<std::ptrdiff_t>(at, static_cast<std::ptrdiff_t>(triangles.size()) - 1))];
    const Eigen::Vector3d &a = vertices[static_cast<std::size_t>(t[0])], &b = vertices[static_cast<std::size_t>(t[1])],
                          &c = vertices[static_cast<std::size_t>(t[2])];
    const Eigen::Vector3d n = (b - a).cross(c - a);
    if (n.norm() < 1e-15) continue;
    double r1 = uni(rng), r2 = uni(rng);
    if (r1 + r2 > 1) r1 = 1 - r1, r2 = 1 - r2;
    out.points.push_back(a + r1 * (b - a) + r2 * (c - a));
    out.normals.push_back(n.normalized());  // OBJ faces wind counter-clockwise seen from outside
  }
  return out;
}

OrientedPointSet ThinToCells(const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>* normals,
                             double spacing) {
  struct Cell {
    Eigen::Vector3d point = Eigen::Vector3d::Zero();  // Eigen does not zero by construction
    Eigen::Vector3d normal = Eigen::Vector3d::Zero();
    int count = 0;
  };
  std::map<std::tuple<long, long, long>, Cell> cells;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d& p = points[i];
    if (!p.allFinite() || (normals && !(*normals)[i].allFinite())) continue;
    Cell& cell = cells[{std::lround(std::floor(p.x() / spacing)), std::lround(std::floor(p.y() / spacing)),
                        std::lround(std::floor(p.z() / spacing))}];
    cell.point += p;
    if (normals) cell.normal += (*normals)[i];
    ++cell.count;
  }
  OrientedPointSet out;
  for (const auto& [key, cell] : cells) {
    if (normals && cell.normal.norm() < 1e-9) continue;
    out.points.push_back(cell.point / cell.count);
    if (normals) out.normals.push_back(cell.normal.normalized());
  }
  return out;
}

OrientedPointSet FromModelCloud(const std::vector<Eigen::Vector3d>& points, double spacing) {
  CheckExtent("model cloud", AcrossOf(points));
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  int valid = 0;
  for (const auto& p : points) {
    if (p.allFinite()) centre += p, ++valid;
  }
  OrientedPointSet out;
  if (valid == 0) return out;
  centre /= valid;
  const std::vector<Eigen::Vector3d> thinned = ThinToCells(points, nullptr, spacing).points;
  // Local plane of the thinned points within 2.5 spacings (at least 1.5 cm).
  const double radius = std::max(2.5 * spacing, 0.015);  // real clouds are noisy at the millimetre scale
  std::vector<int> all(thinned.size());
  std::iota(all.begin(), all.end(), 0);
  const PointGrid grid(thinned, all, radius);
  for (const auto& p : thinned) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    std::vector<Eigen::Vector3d> near;
    grid.ForNeighbours(p, [&](int j) {
      if ((thinned[static_cast<std::size_t>(j)] - p).norm() <= radius) near.push_back(thinned[static_cast<std::size_t>(j)]);
    });
    if (near.size() < 5) continue;
    for (const auto& q : near) mean += q;
    mean /= static_cast<double>(near.size());
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const auto& q : near) cov += (q - mean) * (q - mean).transpose();
    Eigen::Vector3d n = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvectors().col(0);
    if (n.dot(p - centre) < 0) n = -n;
    out.points.push_back(p);
    out.normals.push_back(n);
  }
  return out;
}

OrientedPointSet LoadModelFile(const std::string& path, double spacing) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext == ".obj" || ext == ".OBJ") return SampleObjMesh(path, spacing);
  if (ext == ".pcd" || ext == ".PCD") {
    const PointCloud cloud = ReadPcd(path);
    std::vector<Eigen::Vector3d> points;
    for (const auto& p : cloud.positions()) points.push_back(p.cast<double>());
    OrientedPointSet set;
    try {
      set = FromModelCloud(points, spacing);
    } catch (const Error& e) {
      throw IoError(path + ": " + e.what());
    }
    if (set.points.size() < 50) throw IoError(path + ": too few points for a model (" + std::to_string(set.points.size()) + ")");
    return set;
  }
  throw IoError(path + ": '" + ext + "' is not a model format (.obj mesh or .pcd cloud)");
}

std::string ModelNameProblem(const std::string& name) {
  if (name.empty()) return "the model name is empty";
  if (name.size() > 200) return "the model name is longer than 200 characters";
  for (const unsigned char c : name) {
    if (c < 0x20 || c == 0x7f || c == ' ') {
      return "the model name '" + name + "' holds a space or control character (a recognition reports it as a word)";
    }
  }
  return {};
}

namespace {

// What a library may hold: named models, each name once, finite oriented points.
void CheckModels(const std::vector<std::pair<std::string, OrientedPointSet>>& models, const std::string& path) {
  std::set<std::string> names;
  for (std::size_t i = 0; i < models.size(); ++i) {
    const auto& [name, set] = models[i];
    const std::string where = path + ": model " + std::to_string(i) + (name.empty() ? "" : " ('" + name + "')");
    if (const auto problem = ModelNameProblem(name); !problem.empty()) throw IoError(where + ": " + problem);
    if (!names.insert(name).second) throw IoError(where + ": the name is used by an earlier model too");
    for (std::size_t k = 0; k < set.points.size(); ++k) {
      if (!set.points[k].allFinite() || !set.normals[k].allFinite()) {
        throw IoError(where + ": point " + std::to_string(k) + " or its normal is not finite");
      }
      if (std::abs(set.normals[k].norm() - 1.0) > 0.01) {
        throw IoError(where + ": the normal of point " + std::to_string(k) + " is not a unit vector");
      }
    }
    if (set.points.size() > kMaxModelSamples) {
      throw IoError(where + ": " + std::to_string(set.points.size()) + " points, above the limit of " +
                    std::to_string(kMaxModelSamples));
    }
    try {
      CheckExtent("model", AcrossOf(set.points));
    } catch (const Error& e) {
      throw IoError(where + ": " + e.what());
    }
  }
}

}  // namespace

void SaveLibrary(const std::string& path, const std::vector<std::pair<std::string, OrientedPointSet>>& models) {
  CheckModels(models, path);
  const std::string temporary = path + ".tmp";
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) throw IoError(path + ": cannot write the model library");
    for (const auto& [name, set] : models) {
      PsorrModel m;
      m.name = name;
      m.points = Pack(set.points);
      m.normals = Pack(set.normals);
      const std::vector<std::uint8_t> doc = EncodeFeatures(m);
      out.write(reinterpret_cast<const char*>(doc.data()), static_cast<std::streamsize>(doc.size()));
    }
    if (!out) throw IoError(path + ": writing the model library failed");
  }
  // Replaced whole, so a failed write never leaves half a library.
  std::filesystem::rename(temporary, path);
}

std::vector<std::pair<std::string, OrientedPointSet>> LoadLibraryModels(const std::string& path) {
  RequireFileAtMost(path, kMaxModelLibraryBytes, "model library");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path + ": cannot open the model library");
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::pair<std::string, OrientedPointSet>> out;
  std::size_t at = 0;
  while (at < bytes.size()) {
    if (bytes.size() - at < 5) throw IoError(path + ": truncated after " + std::to_string(out.size()) + " models");
    std::uint32_t length = 0;
    std::memcpy(&length, bytes.data() + at, 4);  // BSON lengths are little-endian, as is every supported host
    if (length < 5 || length > bytes.size() - at) {
      throw IoError(path + ": model " + std::to_string(out.size()) + " is truncated or not BSON");
    }
    PsorrModel m;
    try {
      DecodeFeatures(bytes.data() + at, length, m);
      OrientedPointSet set;
      set.points = Unpack(m.points, "points");
      set.normals = Unpack(m.normals, "normals");
      if (set.points.size() != set.normals.size()) throw Error("points and normals differ in count");
      out.emplace_back(m.name, std::move(set));
    } catch (const Error& e) {
      throw IoError(path + ": model " + std::to_string(out.size()) + ": " + e.what());
    }
    at += length;
  }
  CheckModels(out, path);
  return out;
}

ModelLibrary LoadLibrary(const std::string& path, RecognitionOptions options) {
  ModelLibrary library(std::move(options));
  for (const auto& [name, set] : LoadLibraryModels(path)) library.Add(name, set.points, set.normals);
  return library;
}

}  // namespace percas::annotators::psorr
