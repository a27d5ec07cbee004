#include "orr_baseline.h"

#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <pcl/recognition/ransac_based/obj_rec_ransac.h>

namespace percas::bench {
namespace {

using Clock = std::chrono::steady_clock;
using pcl::recognition::ObjRecRANSAC;

double Seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

// ObjRecRANSAC prints its progress to stdout: silenced while it runs, so
// the benchmark's own output stays readable.
class QuietStdout {
 public:
  QuietStdout() {
    std::fflush(stdout);
    saved_ = dup(1);
    const int null = open("/dev/null", O_WRONLY);
    if (null >= 0) dup2(null, 1), close(null);
  }
  ~QuietStdout() {
    std::fflush(stdout);
    if (saved_ >= 0) dup2(saved_, 1), close(saved_);
  }
  QuietStdout(const QuietStdout&) = delete;
  QuietStdout& operator=(const QuietStdout&) = delete;

 private:
  int saved_ = -1;
};

// The steps of ObjRecRANSAC::recognize, in order, through its protected
// interface: the same recognition, with the hypothesis count and the
// verification time that the public call does not report.
class CountingObjRecRansac : public ObjRecRANSAC {
 public:
  CountingObjRecRansac(const OrrOptions& o)
      : ObjRecRANSAC(static_cast<float>(o.pair_width * o.unit_scale), static_cast<float>(o.voxel_size * o.unit_scale)) {
    visibility_ = static_cast<float>(o.visibility);
    relative_obj_size_ = static_cast<float>(o.relative_object_size);
    if (o.icp_refinement) icpHypothesesRefinementOn(); else icpHypothesesRefinementOff();
  }

  OrrResult RecognizeCounted(const PointCloudIn& scene, const PointCloudN& normals, double success_probability) {
    OrrResult result;
    const auto start = Clock::now();
    clearTestData();
    scene_octree_.build(scene, voxel_size_, &normals);
    scene_octree_proj_.build(scene_octree_, abs_zdist_thresh_, abs_zdist_thresh_);
    scene_octree_points_ = PointCloudIn::Ptr(new PointCloudIn());
    scene_octree_.getFullLeavesPoints(*scene_octree_points_);
    if (do_icp_hypotheses_refinement_) {
      trimmed_icp_.init(scene_octree_points_);
      trimmed_icp_.setNewToOldEnergyRatio(0.99f);
    }
    std::vector<pcl::recognition::ORROctree::Node*>& leaves = scene_octree_.getFullLeaves();
    const int iterations = std::min(computeNumberOfIterations(std::min(success_probability, 0.99)), static_cast<int>(leaves.size()));
    sampleOrientedPointPairs(iterations, leaves, sampled_oriented_point_pairs_);
    std::list<pcl::recognition::HypothesisBase> generated;
    result.hypotheses = static_cast<std::size_t>(generateHypotheses(sampled_oriented_point_pairs_, generated));

    const auto verify_start = Clock::now();
    HypothesisOctree grouped;
    groupHypotheses(generated, static_cast<int>(result.hypotheses), transform_space_, grouped);
    result.verify_seconds = Seconds(verify_start, Clock::now());
    // Each occupied rotation space tests its most-voted transform per model.
    result.verified = static_cast<std::size_t>(transform_space_.getNumberOfOccupiedRotationSpaces()) * model_library_.getModels().size();
    generated.clear();

    pcl::recognition::ORRGraph<pcl::recognition::Hypothesis> close;
    buildGraphOfCloseHypotheses(grouped, close);
    filterGraphOfCloseHypotheses(close, accepted_hypotheses_);
    close.clear();
    std::vector<BVHH::BoundedObject*> bounded;
    for (auto& h : accepted_hypotheses_) {
      auto* object = new BVHH::BoundedObject(&h);
      h.computeCenterOfMass(object->getCentroid());
      h.computeBounds(object->getBounds());
      bounded.push_back(object);
    }
    std::list<Output> recognized;
    {
      BVHH bvh;
      bvh.build(bounded);
      pcl::recognition::ORRGraph<pcl::recognition::Hypothesis*> conflicts;
      buildGraphOfConflictingHypotheses(bvh, conflicts);
      filterGraphOfConflictingHypotheses(conflicts, recognized);
    }
    for (auto* object : bounded) delete object;  // the BVH does not own them
    clearTestData();
    result.total_seconds = Seconds(start, Clock::now());
    for (const Output& o : recognized) {
      OrrDetection d;
      d.model = o.object_name_;
      d.confidence = o.match_confidence_;
      const float* t = o.rigid_transform_;  // row-major rotation, then translation
      Eigen::Matrix3d r;
      r << t[0], t[1], t[2], t[3], t[4], t[5], t[6], t[7], t[8];
      d.pose.linear() = r;
      d.pose.translation() = Eigen::Vector3d(t[9], t[10], t[11]);
      result.found.push_back(d);
    }
    return result;
  }
};

void ToPcl(const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals, double scale,
           pcl::PointCloud<pcl::PointXYZ>& cloud, pcl::PointCloud<pcl::Normal>& cloud_normals) {
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3f p = (points[i] * scale).cast<float>();
    cloud.push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
    cloud_normals.push_back(pcl::Normal(static_cast<float>(normals[i].x()), static_cast<float>(normals[i].y()), static_cast<float>(normals[i].z())));
  }
}

}  // namespace

struct OrrBaseline::Impl {
  explicit Impl(const OrrOptions& o) : options(o), orr(o) {}
  OrrOptions options;
  CountingObjRecRansac orr;
  // ObjRecRANSAC keeps pointers into the model clouds.
  std::vector<std::unique_ptr<pcl::PointCloud<pcl::PointXYZ>>> model_points;
  std::vector<std::unique_ptr<pcl::PointCloud<pcl::Normal>>> model_normals;
};

OrrBaseline::OrrBaseline(const OrrOptions& options) : impl_(std::make_unique<Impl>(options)) {}
OrrBaseline::~OrrBaseline() = default;

bool OrrBaseline::AddModel(const std::string& name, const std::vector<Eigen::Vector3d>& points,
                           const std::vector<Eigen::Vector3d>& normals) {
  auto cloud = std::make_unique<pcl::PointCloud<pcl::PointXYZ>>();
  auto cloud_normals = std::make_unique<pcl::PointCloud<pcl::Normal>>();
  ToPcl(points, normals, impl_->options.unit_scale, *cloud, *cloud_normals);
  QuietStdout quiet;
  const bool added = impl_->orr.addModel(*cloud, *cloud_normals, name);
  impl_->model_points.push_back(std::move(cloud));
  impl_->model_normals.push_back(std::move(cloud_normals));
  return added;
}

OrrResult OrrBaseline::Recognize(const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals) {
  pcl::PointCloud<pcl::PointXYZ> cloud;
  pcl::PointCloud<pcl::Normal> cloud_normals;
  ToPcl(points, normals, impl_->options.unit_scale, cloud, cloud_normals);
  QuietStdout quiet;
  OrrResult result = impl_->orr.RecognizeCounted(cloud, cloud_normals, impl_->options.success_probability);
  for (auto& d : result.found) d.pose.translation() /= impl_->options.unit_scale;
  return result;
}

}  // namespace percas::bench
