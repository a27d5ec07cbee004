#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include "percas/cas/annotation.h"
#include "percas/cas/camera_intrinsics.h"
#include "percas/cas/hypothesis.h"
#include "percas/cas/image.h"
#include "percas/cas/point_cloud.h"
#include "percas/cas/view.h"

namespace percas {

// The common analysis structure: one sensor frame, its object hypotheses and
// all annotations on them. Movable, never implicitly copied; it holds no
// reference to anything global, so any number can be processed in parallel.
class Cas {
 public:
  Cas() = default;
  Cas(Cas&&) noexcept = default;
  Cas& operator=(Cas&&) noexcept = default;
  Cas(const Cas&) = delete;
  Cas& operator=(const Cas&) = delete;

  // --- frame metadata -------------------------------------------------------
  std::uint64_t frame_index() const noexcept { return frame_index_; }
  void set_frame_index(std::uint64_t index) noexcept { frame_index_ = index; }
  const std::string& frame_id() const noexcept { return frame_id_; }
  void set_frame_id(std::string id) { frame_id_ = std::move(id); }
  const std::string& source() const noexcept { return source_; }  // file path or URI
  void set_source(std::string source) { source_ = std::move(source); }
  std::int64_t stamp_ns() const noexcept { return stamp_ns_; }
  void set_stamp_ns(std::int64_t stamp) noexcept { stamp_ns_ = stamp; }

  // Where a CAS loaded from a perceptual memory came from, so that what a
  // replay adds is written back beside the stored scene instead of as a
  // new one. Empty for frames read from sensors or files.
  struct StoredOrigin {
    std::string memory;                    // the memory's URI
    std::string scene_id;
    std::uint64_t last_annotation_id = 0;  // annotations after this one are new
    std::size_t hypotheses = 0;            // hypotheses after these are new
  };
  const std::optional<StoredOrigin>& origin() const noexcept { return origin_; }
  void set_origin(StoredOrigin origin) { origin_ = std::move(origin); }

  // --- artifact views -------------------------------------------------------
  std::optional<Image>& color() noexcept {
    Accessed(View::kColor);
    return color_;
  }
  const std::optional<Image>& color() const noexcept {
    Accessed(View::kColor);
    return color_;
  }
  std::optional<Image>& depth() noexcept {
    Accessed(View::kDepth);
    return depth_;
  }
  const std::optional<Image>& depth() const noexcept {
    Accessed(View::kDepth);
    return depth_;
  }
  std::optional<PointCloud>& cloud() noexcept {
    Accessed(View::kCloud);
    return cloud_;
  }
  const std::optional<PointCloud>& cloud() const noexcept {
    Accessed(View::kCloud);
    return cloud_;
  }
  std::optional<CameraIntrinsics>& intrinsics() noexcept {
    Accessed(View::kIntrinsics);
    return intrinsics_;
  }
  const std::optional<CameraIntrinsics>& intrinsics() const noexcept {
    Accessed(View::kIntrinsics);
    return intrinsics_;
  }
  std::optional<Eigen::Isometry3d>& camera_to_world() noexcept {
    Accessed(View::kCameraPose);
    return camera_to_world_;
  }
  const std::optional<Eigen::Isometry3d>& camera_to_world() const noexcept {
    Accessed(View::kCameraPose);
    return camera_to_world_;
  }

  bool HasView(View view) const noexcept;
  // The cloud, or throws Error naming the frame when there is none.
  const PointCloud& RequireCloud() const;
  PointCloud& RequireCloud();

  // --- annotations ----------------------------------------------------------
  // Annotations record the annotator that added them: the engine sets the
  // producer before each step (tests may set it by hand).
  const std::string& producer() const noexcept { return producer_; }
  void set_producer(std::string name) { producer_ = std::move(name); }

  template <class T>
  T& Annotate(T value, float confidence = 1.0f) {
    return static_cast<T&>(AddAnnotation(scene_annotations_, std::make_unique<T>(std::move(value)),
                                         confidence));
  }
  template <class T>
  T& Annotate(Hypothesis& hypothesis, T value, float confidence = 1.0f) {
    return static_cast<T&>(AddAnnotation(hypothesis.annotations_,
                                         std::make_unique<T>(std::move(value)), confidence));
  }
  // Untyped form for generic code (deserializers, memory).
  FeatureStructure& Annotate(std::unique_ptr<FeatureStructure> value, float confidence,
                             Hypothesis* hypothesis = nullptr);
  // For deserializers (the perceptual memory): adds an annotation with the
  // id, producer and confidence it was stored with. Throws Error when the id
  // is 0 or already used; ids of later annotations continue after it.
  FeatureStructure& Restore(std::unique_ptr<FeatureStructure> value, std::uint64_t id, std::string annotator,
                            float confidence, Hypothesis* hypothesis = nullptr);
  // Ids of the last added annotation, for FsRef (0 when there is none).
  FsRef LastAnnotationRef() const noexcept { return FsRef{next_annotation_id_ - 1}; }

  const std::vector<Annotation>& scene_annotations() const noexcept { return scene_annotations_; }

  template <class T>
  std::vector<const T*> Select() const {
    return SelectByType<T>(scene_annotations_);
  }

  // The annotation a reference points to (scene or any hypothesis), or nullptr.
  const Annotation* Find(FsRef ref) const noexcept;

  // --- diagnostics ----------------------------------------------------------
  // What a user must hear about this frame although no step failed (no
  // support plane, so no objects): once per frame and step, in the JSON
  // output's "warnings". The step is the producer at the time.
  struct Warning {
    std::string step;
    std::string message;
  };
  void AddWarning(std::string message) { warnings_.push_back({producer_, std::move(message)}); }
  const std::vector<Warning>& warnings() const noexcept { return warnings_; }

  // --- hypotheses -----------------------------------------------------------
  // References stay valid while hypotheses are added (deque).
  Hypothesis& AddHypothesis(std::vector<int> indices, Roi roi);
  // For deserializers: a hypothesis with its stored id ("h<number>" ids
  // keep later AddHypothesis ids unique).
  Hypothesis& RestoreHypothesis(std::string id, std::vector<int> indices, Roi roi);
  std::deque<Hypothesis>& hypotheses() noexcept {
    Accessed(View::kHypotheses);
    return hypotheses_;
  }
  const std::deque<Hypothesis>& hypotheses() const noexcept {
    Accessed(View::kHypotheses);
    return hypotheses_;
  }

 private:
  // Tells the contract check (when one watches this thread) which view a
  // step touched; see detail::TypedReadObserver.
  static void Accessed(View view) noexcept {
    if (auto* observer = detail::CurrentTypedReadObserver()) observer->OnViewRead(view);
  }
  FeatureStructure& AddAnnotation(std::vector<Annotation>& list,
                                  std::unique_ptr<FeatureStructure> value, float confidence);

  std::uint64_t frame_index_ = 0;
  std::optional<StoredOrigin> origin_;
  std::string frame_id_;
  std::string source_;
  std::int64_t stamp_ns_ = 0;

  std::optional<Image> color_;
  std::optional<Image> depth_;
  std::optional<PointCloud> cloud_;
  std::optional<CameraIntrinsics> intrinsics_;
  std::optional<Eigen::Isometry3d> camera_to_world_;

  std::string producer_;
  std::uint64_t next_annotation_id_ = 1;
  std::uint64_t next_hypothesis_id_ = 0;
  std::vector<Annotation> scene_annotations_;
  std::deque<Hypothesis> hypotheses_;
  std::vector<Warning> warnings_;
};

}  // namespace percas
