#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "percas/types/feature_structure.h"

namespace percas {

// An annotation whose type this process cannot decode: not registered (a
// plugin that is not loaded) or stored with another type version. Its
// features stay as the raw BSON document they were stored as, and encoding
// writes that document back unchanged, so nothing is lost by loading and
// storing a scene in a process that lacks the plugin. It has no features of
// its own to visit: JSON shows it as {}.
class OpaqueFeatureStructure final : public FeatureStructure {
 public:
  OpaqueFeatureStructure(std::string type_name, int type_version, std::vector<std::uint8_t> features_bson)
      : type_name_(std::move(type_name)), type_version_(type_version), bson_(std::move(features_bson)) {}

  std::string_view type_name() const override { return type_name_; }
  int type_version() const override { return type_version_; }
  void Accept(FeatureVisitor&) override {}
  std::unique_ptr<FeatureStructure> Clone() const override {
    return std::make_unique<OpaqueFeatureStructure>(*this);
  }
  const std::vector<std::uint8_t>& features_bson() const noexcept { return bson_; }

 private:
  std::string type_name_;
  int type_version_;
  std::vector<std::uint8_t> bson_;
};

}  // namespace percas
