#pragma once

#include <functional>
#include <memory>
#include <string>

#include "percas/types/feature_structure.h"

namespace percas {

// A registered feature-structure type.
struct TypeInfo {
  std::string name;     // "<namespace>.<Name>", e.g. "percas.Plane"
  int version = 1;      // bumped on any change of the stored features
  std::string doc;
  std::string origin;   // "libpercas" or the plugin file that registered it
  std::function<std::unique_ptr<FeatureStructure>()> create;
};

template <class T>
TypeInfo MakeTypeInfo(std::string origin) {
  TypeInfo info;
  info.name = std::string(T::kTypeName);
  info.version = T::kTypeVersion;
  info.doc = std::string(T::kTypeDoc);
  info.origin = std::move(origin);
  info.create = [] { return std::make_unique<T>(); };
  return info;
}

}  // namespace percas
