#pragma once

#include <string>
#include <vector>

#include "percas/cas/annotation.h"
#include "percas/cas/roi.h"

namespace percas {

// An object hypothesis (a SOFA): the cloud points and image region that
// may be one object, and what annotators found out about it.
class Hypothesis {
 public:
  Hypothesis(std::string id, std::vector<int> indices, Roi roi)
      : id_(std::move(id)), indices_(std::move(indices)), roi_(roi) {}
  Hypothesis(Hypothesis&&) noexcept = default;
  Hypothesis& operator=(Hypothesis&&) noexcept = default;
  Hypothesis(const Hypothesis&) = delete;
  Hypothesis& operator=(const Hypothesis&) = delete;

  const std::string& id() const noexcept { return id_; }
  const std::vector<int>& indices() const noexcept { return indices_; }
  std::vector<int>& mutable_indices() noexcept { return indices_; }
  const Roi& roi() const noexcept { return roi_; }
  void set_roi(const Roi& roi) noexcept { roi_ = roi; }

  const std::vector<Annotation>& annotations() const noexcept { return annotations_; }

  // All annotations of type T, in the order they were added.
  template <class T>
  std::vector<const T*> Select() const {
    return SelectByType<T>(annotations_);
  }
  // The last annotation of type T (name and version, see FeatureAs), or nullptr.
  template <class T>
  const T* Find() const {
    for (auto it = annotations_.rbegin(); it != annotations_.rend(); ++it) {
      if (const T* value = FeatureAs<T>(*it->value)) return value;
    }
    return nullptr;
  }
  // The last annotation of type T with its confidence and producer; `value`
  // is null when there is none.
  template <class T>
  TypedAnnotation<T> FindAnnotation() const {
    for (auto it = annotations_.rbegin(); it != annotations_.rend(); ++it) {
      if (const T* value = FeatureAs<T>(*it->value)) return {value, it->confidence, &*it};
    }
    return {};
  }

 private:
  friend class Cas;
  std::string id_;
  std::vector<int> indices_;
  Roi roi_;
  std::vector<Annotation> annotations_;
};

}  // namespace percas
