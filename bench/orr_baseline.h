#pragma once

#include <Eigen/Geometry>
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

namespace percas::bench {

// PCL's ObjRecRANSAC (Papazov & Burschka 2010) as the baseline PSORR is
// measured against. Its header costs seconds to compile, so it is kept in
// this one translation unit, behind a header without PCL.
struct OrrOptions {
  double pair_width = 0.04;           // metres between the two points of a sampled pair
  double voxel_size = 0.005;          // octree leaf size, metres
  double success_probability = 0.99;  // decides the number of sampled pairs
  double visibility = 0.2;            // share of the model that must be seen (PCL's default)
  double relative_object_size = 0.05; // object's share of the scene (PCL's default)
  bool icp_refinement = true;
  double unit_scale = 1;              // coordinates are multiplied by this for PCL (1000: millimetres)
};

struct OrrDetection {
  std::string model;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // model to scene coordinates
  double confidence = 0;
};

struct OrrResult {
  std::vector<OrrDetection> found;
  std::size_t hypotheses = 0;           // rigid transforms generated from hash matches
  std::size_t verified = 0;             // hypotheses tested against the scene (grouped representatives)
  double verify_seconds = 0;            // grouping and testing
  double total_seconds = 0;             // the whole recognition, octree included
};

class OrrBaseline {
 public:
  explicit OrrBaseline(const OrrOptions& options);
  ~OrrBaseline();
  OrrBaseline(const OrrBaseline&) = delete;
  OrrBaseline& operator=(const OrrBaseline&) = delete;

  // Oriented model points (outward normals), model coordinates. False when
  // PCL refuses the model.
  bool AddModel(const std::string& name, const std::vector<Eigen::Vector3d>& points,
                const std::vector<Eigen::Vector3d>& normals);
  // Scene points with normals towards the sensor.
  OrrResult Recognize(const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace percas::bench
