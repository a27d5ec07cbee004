#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "percas/types/feature_structure.h"

namespace percas {

// One feature structure attached to the scene or to an object hypothesis,
// with the annotator that produced it and its confidence in [0, 1].
struct Annotation {
  std::uint64_t id = 0;  // unique within its CAS; target of FsRef
  std::string annotator;
  float confidence = 1.0f;
  std::unique_ptr<FeatureStructure> value;
};

// One annotation read as a T (see Hypothesis::FindAnnotation).
template <class T>
struct TypedAnnotation {
  const T* value = nullptr;
  float confidence = 0.0f;
  const Annotation* annotation = nullptr;
  explicit operator bool() const noexcept { return value != nullptr; }
};

// All annotations of type T (name and version, see FeatureAs) in
// `annotations`, in the order they were added.
template <class T>
std::vector<const T*> SelectByType(const std::vector<Annotation>& annotations) {
  std::vector<const T*> out;
  for (const auto& a : annotations) {
    if (const T* value = FeatureAs<T>(*a.value)) out.push_back(value);
  }
  return out;
}

}  // namespace percas
