#include "percas/cas/cas.h"

#include <algorithm>

#include "percas/error.h"

namespace percas {

bool Cas::HasView(View view) const noexcept {
  Accessed(view);
  switch (view) {
    case View::kColor: return color_.has_value();
    case View::kDepth: return depth_.has_value();
    case View::kCloud: return cloud_.has_value();
    case View::kNormals: return cloud_ && cloud_->has_normals();
    case View::kLabels: return cloud_ && cloud_->has_labels();
    case View::kIntrinsics: return intrinsics_.has_value();
    case View::kCameraPose: return camera_to_world_.has_value();
    case View::kHypotheses: return !hypotheses_.empty();
    case View::kColorLabels: return cloud_ && cloud_->FindAttribute(kColorLabelAttribute) != nullptr;
  }
  return false;
}

const PointCloud& Cas::RequireCloud() const {
  Accessed(View::kCloud);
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

FeatureStructure& Cas::Restore(std::unique_ptr<FeatureStructure> value, std::uint64_t id, std::string annotator,
                              float confidence, Hypothesis* hypothesis) {
  if (!value) throw Error("Cas::Restore: null feature structure");
  if (id == 0) throw Error("Cas::Restore: annotation id 0 is reserved for 'no reference'");
  if (Find(FsRef{id})) throw Error("Cas::Restore: annotation id " + std::to_string(id) + " is used twice");
  auto& list = hypothesis ? hypothesis->annotations_ : scene_annotations_;
  Annotation a;
  a.id = id;
  a.annotator = std::move(annotator);
  a.confidence = confidence;
  a.value = std::move(value);
  list.push_back(std::move(a));
  next_annotation_id_ = std::max(next_annotation_id_, id + 1);
  return *list.back().value;
}

Hypothesis& Cas::RestoreHypothesis(std::string id, std::vector<int> indices, Roi roi) {
  if (id.size() > 1 && id.size() < 19 && id[0] == 'h' && id.find_first_not_of("0123456789", 1) == std::string::npos) {
    next_hypothesis_id_ = std::max<std::uint64_t>(next_hypothesis_id_, std::stoull(id.substr(1)) + 1);
  }
  hypotheses_.emplace_back(std::move(id), std::move(indices), roi);
  return hypotheses_.back();
}

Hypothesis& Cas::AddHypothesis(std::vector<int> indices, Roi roi) {
  hypotheses_.emplace_back("h" + std::to_string(next_hypothesis_id_++), std::move(indices), roi);
  return hypotheses_.back();
}

}  // namespace percas
