#include "percas/cas/cas.h"

#include "percas/error.h"

namespace percas {

bool Cas::HasView(View view) const noexcept {
  switch (view) {
    case View::kColor: return color_.has_value();
    case View::kDepth: return depth_.has_value();
    case View::kCloud: return cloud_.has_value();
    case View::kNormals: return cloud_ && cloud_->has_normals();
    case View::kLabels: return cloud_ && cloud_->has_labels();
    case View::kIntrinsics: return intrinsics_.has_value();
    case View::kCameraPose: return camera_to_world_.has_value();
    case View::kHypotheses: return !hypotheses_.empty();
  }
  return false;
}

const PointCloud& Cas::RequireCloud() const {
  if (!cloud_) {
    throw Error("frame " + std::to_string(frame_index_) + " (" + source_ + ") has no point cloud");
  }
  return *cloud_;
}

PointCloud& Cas::RequireCloud() {
  return const_cast<PointCloud&>(static_cast<const Cas&>(*this).RequireCloud());
}

FeatureStructure& Cas::AddAnnotation(std::vector<Annotation>& list,
                                      std::unique_ptr<FeatureStructure> value, float confidence) {
  if (!value) throw Error("Cas::Annotate: null feature structure");
  Annotation a;
  a.id = next_annotation_id_++;
  a.annotator = producer_;
  a.confidence = confidence;
  a.value = std::move(value);
  list.push_back(std::move(a));
  return *list.back().value;
}

FeatureStructure& Cas::Annotate(std::unique_ptr<FeatureStructure> value, float confidence,
                                Hypothesis* hypothesis) {
  return AddAnnotation(hypothesis ? hypothesis->annotations_ : scene_annotations_, std::move(value),
                       confidence);
}

const Annotation* Cas::Find(FsRef ref) const noexcept {
  if (!ref.valid()) return nullptr;
  for (const auto& a : scene_annotations_) {
    if (a.id == ref.id) return &a;
  }
  for (const auto& h : hypotheses_) {
    for (const auto& a : h.annotations()) {
      if (a.id == ref.id) return &a;
    }
  }
  return nullptr;
}

Hypothesis& Cas::AddHypothesis(std::vector<int> indices, Roi roi) {
  hypotheses_.emplace_back("h" + std::to_string(next_hypothesis_id_++), std::move(indices), roi);
  return hypotheses_.back();
}

}  // namespace percas
