#include "plane_detection.h"

#include <pcl/segmentation/organized_multi_plane_segmentation.h>

#include <Eigen/Eigenvalues>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>

#include "common/pcl_bridge.h"
#include "percas/error.h"
#include "common/plane_geometry.h"
#include "common/union_find.h"

namespace percas::annotators {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

// Least-squares plane through the given points (PCA), normal towards the
// sensor. Large sets are evenly subsampled to 20k points: a table's plane is
// as well determined by 20k of its points as by 200k, and refits happen at
// every merge.
Eigen::Vector4f FitPlane(const PointCloud& cloud, const std::vector<int>& indices) {
  const std::size_t step = std::max<std::size_t>(1, indices.size() / 20000);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  std::size_t n = 0;
  for (std::size_t k = 0; k < indices.size(); k += step, ++n) mean += cloud.positions()[indices[k]].cast<double>();
  mean /= static_cast<double>(n);
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (std::size_t k = 0; k < indices.size(); k += step) {
    const Eigen::Vector3d r = cloud.positions()[indices[k]].cast<double>() - mean;
    covariance += r * r.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(covariance);
  Eigen::Vector3d normal = solver.eigenvectors().col(0);
  double d = -normal.dot(mean);
  if (d < 0) {
    normal = -normal;
    d = -d;
  }
  return Eigen::Vector4f(static_cast<float>(normal.x()), static_cast<float>(normal.y()), static_cast<float>(normal.z()),
                         static_cast<float>(d));
}

std::vector<Eigen::Vector3f> HullOf(const PointCloud& cloud, const DetectedPlane& plane, int samples) {
  const PlaneFrame frame(plane.coefficients);
  const std::size_t step = std::max<std::size_t>(1, plane.inliers.size() / static_cast<std::size_t>(samples));
  std::vector<Eigen::Vector2f> projected;
  for (std::size_t k = 0; k < plane.inliers.size(); k += step) {
    const Eigen::Vector3f q = frame.ToPlane(cloud.positions()[plane.inliers[k]]);
    projected.emplace_back(q.x(), q.y());
  }
  // Hull points of the sample plus the extreme inliers would be exact; the
  // sample is dense enough for footprints and keeps this O(samples).
  std::vector<Eigen::Vector3f> hull;
  for (const auto& p : ConvexHull2D(std::move(projected))) hull.push_back(frame.FromPlane({p.x(), p.y(), 0.f}));
  return hull;
}

// Completion gives a plane every point of the frame on it, so a table's
// plane also takes a sideboard at the same height across the room. Its
// inliers are binned on a grid in the plane; occupied cells within
// region_gap of each other form one region (objects on a table occlude
// less than that of it, so a table stays one region around them). Each
// region with min_inliers points is a plane of its own; smaller ones are
// dropped from it.
std::vector<DetectedPlane> SplitIntoRegions(const PointCloud& cloud, std::vector<DetectedPlane> planes,
                                            const PlaneDetectionOptions& o) {
  const float cell = static_cast<float>(o.region_cell);
  const int reach = std::max(1, static_cast<int>(std::ceil(o.region_gap / o.region_cell)));
  constexpr std::int64_t kMaxCells = 4 << 20;  // a dense grid up to 100 m × 100 m at 5 cm
  std::vector<DetectedPlane> out;
  for (auto& plane : planes) {
    const PlaneFrame frame(plane.coefficients);
    std::vector<Eigen::Vector2i> at(plane.inliers.size());
    Eigen::Vector2i lo(std::numeric_limits<int>::max(), std::numeric_limits<int>::max());
    Eigen::Vector2i hi = -lo;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, plane.inliers.size(), 8192),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        for (std::size_t k = r.begin(); k < r.end(); ++k) {
                          const Eigen::Vector3f q =
                              frame.ToPlane(cloud.positions()[static_cast<std::size_t>(plane.inliers[k])]);
                          at[k] = Eigen::Vector2i(static_cast<int>(std::floor(q.x() / cell)),
                                                  static_cast<int>(std::floor(q.y() / cell)));
                        }
                      });
    for (const auto& c : at) {
      lo = lo.cwiseMin(c);
      hi = hi.cwiseMax(c);
    }
    const std::int64_t w = static_cast<std::int64_t>(hi.x()) - lo.x() + 1, h = static_cast<std::int64_t>(hi.y()) - lo.y() + 1;
    if (plane.inliers.empty() || w * h > kMaxCells || (w <= reach + 1 && h <= reach + 1)) {
      out.push_back(std::move(plane));  // one region, or too spread to grid densely
      continue;
    }
    // Occupied cells of a dense grid, joined to occupied cells within reach.
    std::vector<char> occupied(static_cast<std::size_t>(w * h), 0);
    auto index = [&](const Eigen::Vector2i& c) {
      return static_cast<std::size_t>((c.y() - lo.y()) * w + (c.x() - lo.x()));
    };
    for (const auto& c : at) occupied[index(c)] = 1;
    UnionFind sets(occupied.size());
    for (std::int64_t y = 0; y < h; ++y) {
      for (std::int64_t x = 0; x < w; ++x) {
        const auto c = static_cast<std::size_t>(y * w + x);
        if (!occupied[c]) continue;
        // Half the neighbourhood: each pair of cells once.
        for (std::int64_t dy = 0; dy <= reach && y + dy < h; ++dy) {
          for (std::int64_t dx = dy == 0 ? 1 : -reach; dx <= reach; ++dx) {
            if (x + dx < 0 || x + dx >= w) continue;
            const auto n = static_cast<std::size_t>((y + dy) * w + x + dx);
            if (occupied[n]) sets.Unite(c, n);
          }
        }
      }
    }
    // Regions in the order of their first cell, so the split is reproducible.
    std::vector<int> region_of_root(occupied.size(), -1);
    std::vector<std::vector<int>> regions;
    for (std::size_t c = 0; c < occupied.size(); ++c) {
      if (occupied[c] && sets.Find(c) == c) {
        region_of_root[c] = static_cast<int>(regions.size());
        regions.emplace_back();
      }
    }
    if (regions.size() == 1) {
      out.push_back(std::move(plane));
      continue;
    }
    for (std::size_t k = 0; k < plane.inliers.size(); ++k) {
      regions[static_cast<std::size_t>(region_of_root[sets.Find(index(at[k]))])].push_back(plane.inliers[k]);
    }
    for (auto& inliers : regions) {
      if (static_cast<int>(inliers.size()) < o.min_inliers) continue;
      DetectedPlane region;
      region.inliers = std::move(inliers);
      region.coefficients = FitPlane(cloud, region.inliers);
      out.push_back(std::move(region));
    }
  }
  return out;
}

}  // namespace

bool PoseIsGravityAligned(const std::vector<DetectedPlane>& planes, const Eigen::Isometry3d& camera_to_world,
                          const PlaneDetectionOptions& o) {
  if (planes.empty()) return true;
  const double level_cos = std::cos(o.horizontal_tolerance_deg * kDegToRad);
  // Planes of at least 5 % of the largest one's points: a table seen past a
  // large floor still counts, fragments do not.
  const std::size_t enough = std::max<std::size_t>(1, planes.front().inliers.size() / 20);
  std::vector<const DetectedPlane*> large;
  for (const auto& p : planes) {
    if (p.inliers.size() < enough) continue;
    const Eigen::Vector3d n_world = camera_to_world.linear() * p.coefficients.head<3>().cast<double>();
    if (std::abs(n_world.z()) > level_cos) return true;  // a large level plane: z is up
    large.push_back(&p);
  }
  // No large plane is level in the world frame, yet two of them share one
  // normal at different offsets (floor and table, table and shelf): that
  // normal is up, and the pose's world frame is not gravity-aligned.
  for (std::size_t a = 0; a < large.size(); ++a) {
    for (std::size_t b = a + 1; b < large.size(); ++b) {
      const float cos = large[a]->coefficients.head<3>().dot(large[b]->coefficients.head<3>());
      if (cos > level_cos && std::abs(large[a]->coefficients[3] - large[b]->coefficients[3]) > 0.1f) return false;
    }
  }
  return true;
}

namespace {

// Without a pose, a support with fewer than a quarter of the largest
// plane's points (but at least 5 %) must be parallel to it within the merge
// angle, lie this far (metres) nearer than it along the normal and cover
// this much (square metres): a table above a floor.
constexpr float kTableOverFloor = 0.4f;
constexpr float kMinSupportArea = 0.15f;
// A level plane this little above another is a fragment of it, not the tops of things on it.
constexpr float kMinTopRise = 0.02f;
// Level planes this close to the floor's offset are parts of the floor.
constexpr float kFloorLevel = 0.05f;

float PolygonArea(const std::vector<Eigen::Vector2f>& polygon) {
  float twice = 0;
  for (std::size_t k = 0; k < polygon.size(); ++k) {
    const auto& a = polygon[k];
    const auto& b = polygon[(k + 1) % polygon.size()];
    twice += a.x() * b.y() - b.x() * a.y();
  }
  return std::abs(twice) / 2;
}

// The tops of things standing on `below`: a level plane less than
// kTableOverFloor above it (nearer the sensor along the shared normal),
// over it (the middle of its outline within below's) and with under half
// its points or an outline under half the size of its. Cartons of one
// height give one plane of their tops, nearer than the table, and near
// the camera it can hold a quarter of a floor's points, or more than half
// of the table's. (The outline of tops far apart spans the table between
// them, so neither test alone will do.)
bool IsTopsOfObjectsOn(const DetectedPlane& top, const DetectedPlane& below) {
  const float rise = below.coefficients[3] - top.coefficients[3];
  if (rise <= kMinTopRise || rise >= kTableOverFloor || top.hull.empty()) return false;
  const PlaneFrame frame(below.coefficients);
  const std::vector<Eigen::Vector2f> outline = HullInPlane(frame, below.hull);
  if (outline.size() < 3) return false;
  // Fewer points, or a smaller outline: large cartons near the camera can
  // hold more than half the points of the table they stand on.
  if (2 * top.inliers.size() >= below.inliers.size() &&
      2 * PolygonArea(HullInPlane(PlaneFrame(top.coefficients), top.hull)) >= PolygonArea(outline)) {
    return false;
  }
  Eigen::Vector3f middle = Eigen::Vector3f::Zero();
  for (const auto& corner : top.hull) middle += corner;
  const Eigen::Vector3f q = frame.ToPlane(middle / static_cast<float>(top.hull.size()));
  return InsideConvexPolygon(outline, Eigen::Vector2f(q.x(), q.y()));
}

// Roles about `up` (in the sensor frame): the level planes are those whose
// normal (towards the sensor) is within horizontal_tolerance_deg of it, so
// the sensor is above them; the reference is the largest of them.
void AssignRolesAbout(std::vector<DetectedPlane>& planes, const Eigen::Vector3f& up, const PlaneDetectionOptions& o) {
  const double level_cos = std::cos(o.horizontal_tolerance_deg * kDegToRad);
  const double vertical_sin = std::sin(o.horizontal_tolerance_deg * kDegToRad);
  std::vector<std::size_t> level;  // largest first, as the planes are sorted
  for (std::size_t i = 0; i < planes.size(); ++i) {
    const float along = planes[i].coefficients.head<3>().dot(up);
    if (along >= level_cos) {
      level.push_back(i);
    } else if (std::abs(along) < vertical_sin) {
      planes[i].role = PlaneRole::kWall;
    }
  }
  if (level.empty()) return;
  const DetectedPlane& largest = planes[level.front()];
  const std::size_t enough = largest.inliers.size() / 4;
  std::vector<std::size_t> candidates;  // the planes that may be the support or the floor
  for (const std::size_t i : level) {
    const auto& p = planes[i];
    // A table seen past a larger floor may have fewer points than a
    // quarter of the floor's; it stands well above it (a box top on a
    // table does not) and spans more than a box top.
    // Parallel within the merge angle: a plane cut across object tops by
    // noise is a few degrees off.
    const bool table_over_floor =
        p.coefficients.head<3>().dot(largest.coefficients.head<3>()) >= std::cos(o.merge_angle_deg * kDegToRad) &&
        p.inliers.size() * 20 >= largest.inliers.size() &&
        largest.coefficients[3] - p.coefficients[3] > kTableOverFloor &&
        PolygonArea(HullInPlane(PlaneFrame(p.coefficients), p.hull)) >= kMinSupportArea;
    if (p.inliers.size() < enough && !table_over_floor) continue;
    candidates.push_back(i);
  }
  int nearest = -1, farthest = -1;
  for (const std::size_t i : candidates) {
    const auto& p = planes[i];
    const bool tops = std::any_of(candidates.begin(), candidates.end(),
                                  [&](std::size_t k) { return k != i && IsTopsOfObjectsOn(p, planes[k]); });
    if (tops) continue;
    if (nearest < 0 || p.coefficients[3] < planes[nearest].coefficients[3]) nearest = static_cast<int>(i);
    if (farthest < 0 || p.coefficients[3] > planes[farthest].coefficients[3]) farthest = static_cast<int>(i);
  }
  if (nearest < 0) return;
  planes[nearest].role = PlaneRole::kSupport;
  if (farthest == nearest || planes[farthest].coefficients[3] - planes[nearest].coefficients[3] <= 0.3f) return;
  // The floor, and the other regions of it (SplitIntoRegions: the floor
  // either side of a table is two planes at one level).
  const float floor_offset = planes[farthest].coefficients[3];
  for (const std::size_t i : level) {
    if (planes[i].role == PlaneRole::kOther && std::abs(planes[i].coefficients[3] - floor_offset) < kFloorLevel) {
      planes[i].role = PlaneRole::kFloor;
    }
  }
}

// Segments stop where normal noise grows (far points), so each plane takes
// every point of the frame that lies on it: within the depth-scaled distance
// threshold and with a normal that agrees within 30°. One pass for all
// planes, points split between threads; a point goes to the first (largest)
// plane it fits.
void CollectInliers(const PointCloud& cloud, std::vector<DetectedPlane>& planes, double distance_threshold) {
  if (planes.empty()) return;
  const float cos_limit = 0.866f;
  std::vector<std::int8_t> owner(cloud.size(), -1);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, cloud.size(), 8192), [&](const tbb::blocked_range<std::size_t>& chunk) {
    for (std::size_t i = chunk.begin(); i < chunk.end(); ++i) {
      const auto& p = cloud.positions()[i];
      if (!PointCloud::IsValid(p)) continue;
      const float limit = static_cast<float>(distance_threshold) * std::max(1.f, p.z());
      const auto& normal = cloud.normals()[i];
      const bool has_normal = normal.allFinite();
      for (std::size_t k = 0; k < planes.size() && k < 127; ++k) {
        const Eigen::Vector3f n = planes[k].coefficients.head<3>();
        if (std::abs(n.dot(p) + planes[k].coefficients[3]) > limit) continue;
        if (has_normal && normal.dot(n) < cos_limit) continue;
        owner[i] = static_cast<std::int8_t>(k);
        break;
      }
    }
  });
  std::vector<std::vector<int>> inliers(planes.size());
  for (std::size_t i = 0; i < owner.size(); ++i) {
    if (owner[i] >= 0) inliers[owner[i]].push_back(static_cast<int>(i));
  }
  for (std::size_t k = 0; k < planes.size(); ++k) {
    if (inliers[k].size() >= planes[k].inliers.size() && inliers[k].size() >= 3) {
      planes[k].inliers = std::move(inliers[k]);
      planes[k].coefficients = FitPlane(cloud, planes[k].inliers);
    }
  }
}

// Organized clouds: PCL's multi-plane segmentation (region growing on the
// normals of the pixel grid) on a decimated grid.
std::vector<DetectedPlane> OrganizedSegments(const PointCloud& cloud, const PlaneDetectionOptions& options) {
  // Segmentation input: every step-th pixel of every step-th row.
  const int step = std::max(1, options.decimation);
  const int w = (cloud.width() + step - 1) / step, h = (cloud.height() + step - 1) / step;
  auto points = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>(w, h);
  points->is_dense = false;
  auto normals = pcl::make_shared<pcl::PointCloud<pcl::Normal>>(w, h);
  normals->is_dense = false;
  std::vector<int> full_index(static_cast<std::size_t>(w) * h);
  const auto* curvature = cloud.FindAttribute("curvature");
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const std::size_t k = static_cast<std::size_t>(y) * w + x;
      const int i = y * step * cloud.width() + x * step;
      full_index[k] = i;
      const auto& p = cloud.positions()[i];
      (*points)[k] = pcl::PointXYZ(p.x(), p.y(), p.z());
      const auto& n = cloud.normals()[i];
      (*normals)[k] = pcl::Normal(n.x(), n.y(), n.z());
      // No curvature (organized normals have none): let every point seed a plane.
      const float c = curvature ? (*curvature)[i] : 0.f;
      (*normals)[k].curvature = std::isfinite(c) ? c : 0.f;
    }
  }

  // A fresh segmenter per frame: reusing its label cloud crashes PCL 1.13.
  pcl::OrganizedMultiPlaneSegmentation<pcl::PointXYZ, pcl::Normal, pcl::Label> segmenter;
  segmenter.setInputCloud(points);
  segmenter.setInputNormals(normals);
  segmenter.setMinInliers(static_cast<unsigned>(std::max(3, options.min_inliers / (step * step))));
  segmenter.setAngularThreshold(options.angular_threshold_deg * kDegToRad);
  segmenter.setDistanceThreshold(options.distance_threshold);
  segmenter.setMaximumCurvature(options.max_curvature);
  std::vector<pcl::ModelCoefficients> coefficients;
  std::vector<pcl::PointIndices> inliers;
  segmenter.segment(coefficients, inliers);

  std::vector<DetectedPlane> segments;
  for (std::size_t s = 0; s < inliers.size(); ++s) {
    DetectedPlane p;
    p.inliers.reserve(inliers[s].indices.size());
    for (int k : inliers[s].indices) p.inliers.push_back(full_index[k]);
    p.coefficients = FitPlane(cloud, p.inliers);  // also orients it towards the sensor
    segments.push_back(std::move(p));
  }
  return segments;
}

// Unorganized clouds (filtered, merged, LiDAR): RANSAC with normals on an
// even sample of at most 20k points (a plane of min_inliers still has
// hundreds of sample points), one plane at a time, each plane's sample
// inliers removed before the next. A sample point supports a plane when it
// lies within the distance threshold and its normal agrees within 30°. A
// plane is kept when its share of the sample, scaled to the whole cloud,
// reaches min_inliers; completion then collects every point of the cloud on
// it. Seeded, so a frame always gives the same planes. (PCL's
// SampleConsensusModelNormalPlane spends most of its time in acos.)
std::vector<DetectedPlane> SampledRansacSegments(const PointCloud& cloud, const PlaneDetectionOptions& options) {
  constexpr std::size_t kSample = 20000;
  constexpr int kMaxPlanes = 8;
  constexpr int kMaxIterations = 300;
  constexpr float kNormalCos = 0.866f;
  std::vector<int> valid;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (PointCloud::IsValid(cloud.positions()[i]) && cloud.normals()[i].allFinite()) valid.push_back(static_cast<int>(i));
  }
  const std::size_t step = std::max<std::size_t>(1, valid.size() / kSample);
  std::vector<int> sample;
  for (std::size_t k = 0; k < valid.size(); k += step) sample.push_back(valid[k]);
  const double scale = static_cast<double>(valid.size()) / std::max<std::size_t>(1, sample.size());
  const auto& pts = cloud.positions();
  const auto& normals = cloud.normals();
  const auto threshold = static_cast<float>(options.distance_threshold);
  std::mt19937 rng(12345);
  std::vector<DetectedPlane> segments;
  std::vector<int> remaining = sample;
  for (int found = 0; found < kMaxPlanes; ++found) {
    if (remaining.size() < 3 || static_cast<double>(remaining.size()) * scale < options.min_inliers) break;
    std::uniform_int_distribution<std::size_t> pick(0, remaining.size() - 1);
    auto supports = [&](const Eigen::Vector3f& n, float d, int i) {
      const auto& p = pts[static_cast<std::size_t>(i)];
      return std::abs(n.dot(p) + d) <= threshold * std::max(1.f, p.z()) &&
             std::abs(n.dot(normals[static_cast<std::size_t>(i)])) >= kNormalCos;
    };
    std::size_t best_count = 0;
    Eigen::Vector3f best_n = Eigen::Vector3f::Zero();
    float best_d = 0;
    int iterations = kMaxIterations;
    for (int it = 0; it < iterations; ++it) {
      const auto& a = pts[static_cast<std::size_t>(remaining[pick(rng)])];
      const auto& b = pts[static_cast<std::size_t>(remaining[pick(rng)])];
      const auto& c = pts[static_cast<std::size_t>(remaining[pick(rng)])];
      Eigen::Vector3f n = (b - a).cross(c - a);
      if (n.norm() < 1e-9f) continue;
      n.normalize();
      const float d = -n.dot(a);
      std::size_t count = 0;
      for (int i : remaining) count += supports(n, d, i);
      if (count > best_count) {
        best_count = count;
        best_n = n;
        best_d = d;
        // Iterations for 99 % confidence of one all-inlier sample at this share.
        const double share = static_cast<double>(count) / static_cast<double>(remaining.size());
        const double miss = 1.0 - share * share * share;
        if (miss <= 0) break;
        // In double before the cast: a small share asks for more than INT_MAX.
        const double needed = std::ceil(std::log(0.01) / std::log(miss)) + 1;
        iterations = static_cast<int>(std::min<double>(kMaxIterations, needed));
      }
    }
    if (static_cast<double>(best_count) * scale < options.min_inliers) break;
    DetectedPlane p;
    std::vector<int> rest;
    for (int i : remaining) (supports(best_n, best_d, i) ? p.inliers : rest).push_back(i);
    p.coefficients = FitPlane(cloud, p.inliers);
    segments.push_back(std::move(p));
    remaining = std::move(rest);
  }
  return segments;
}

}  // namespace

std::vector<DetectedPlane> DetectPlanes(const PointCloud& cloud,
                                        const std::optional<Eigen::Isometry3d>& camera_to_world,
                                        const PlaneDetectionOptions& options) {
  if (!cloud.has_normals()) throw Error("plane detection needs normals (run NormalEstimator first)");
  std::vector<DetectedPlane> segments =
      cloud.organized() ? OrganizedSegments(cloud, options) : SampledRansacSegments(cloud, options);
  std::sort(segments.begin(), segments.end(),
            [](const DetectedPlane& a, const DetectedPlane& b) { return a.inliers.size() > b.inliers.size(); });

  // Objects split a table into several segments of one plane: merge them.
  const double merge_cos = std::cos(options.merge_angle_deg * kDegToRad);
  std::vector<DetectedPlane> planes;
  for (auto& s : segments) {
    auto same = std::find_if(planes.begin(), planes.end(), [&](const DetectedPlane& p) {
      return p.coefficients.head<3>().dot(s.coefficients.head<3>()) > merge_cos &&
             std::abs(p.coefficients[3] - s.coefficients[3]) < options.merge_distance;
    });
    if (same == planes.end()) {
      planes.push_back(std::move(s));
    } else {
      same->inliers.insert(same->inliers.end(), s.inliers.begin(), s.inliers.end());
      same->coefficients = FitPlane(cloud, same->inliers);
    }
  }
  CollectInliers(cloud, planes, options.distance_threshold);
  planes = SplitIntoRegions(cloud, std::move(planes), options);
  std::sort(planes.begin(), planes.end(),
            [](const DetectedPlane& a, const DetectedPlane& b) { return a.inliers.size() > b.inliers.size(); });

  for (auto& p : planes) p.hull = HullOf(cloud, p, options.hull_samples);
  // With a gravity-aligned pose, up is the world's z; else the largest
  // plane is taken as level. Either way the roles come from the planes'
  // places relative to each other and the sensor, never from an absolute
  // height: poses put the world's origin on the floor or on the table.
  if (planes.empty()) return planes;
  const Eigen::Vector3f up =
      camera_to_world && PoseIsGravityAligned(planes, *camera_to_world, options)
          ? (camera_to_world->linear().transpose() * Eigen::Vector3d::UnitZ()).cast<float>().eval()
          : planes.front().coefficients.head<3>().eval();
  AssignRolesAbout(planes, up, options);
  return planes;
}

}  // namespace percas::annotators
