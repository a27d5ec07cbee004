#pragma once

#include <string>
#include <utility>
#include <vector>

#include "percas/annotator/annotator_spec.h"
#include "percas/types/type_info.h"

namespace percas {

// What a plugin hands to the loader. It only collects: the loader checks
// names and clashes afterwards, in libpercas, so that no exception is thrown
// through the plugin's code.
class PluginRegistrar {
 public:
  explicit PluginRegistrar(std::string origin) : origin_(std::move(origin)) {}

  template <class A>
  void Annotator(std::string name) {
    annotators_.push_back(MakeAnnotatorFactory<A>(std::move(name), origin_));
  }
  template <class T>
  void Type() {
    types_.push_back(MakeTypeInfo<T>(origin_));
  }

  const std::string& origin() const noexcept { return origin_; }
  std::vector<AnnotatorFactory>& annotators() noexcept { return annotators_; }
  std::vector<TypeInfo>& types() noexcept { return types_; }

 private:
  std::string origin_;
  std::vector<AnnotatorFactory> annotators_;
  std::vector<TypeInfo> types_;
};

}  // namespace percas
