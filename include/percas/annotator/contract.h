#pragma once

#include <string>
#include <vector>

#include "percas/annotator/services.h"
#include "percas/cas/view.h"

namespace percas {

// What an annotator reads and writes: artifact views and annotation types
// (by registered type name), plus the value domain of its symbolic outputs.
// The pipeline validator checks every read against the source and the
// earlier steps before the first frame is read. Optional reads are used when
// present (a 3-D fit refines a shape decision) and are not required.
struct Contract {
  struct Domain {
    std::string feature;  // "<TypeName>.<feature>", e.g. "percas.Shape.shape"
    std::vector<std::string> values;
  };
  // A queryable attribute of the objects it annotates: `key` as queries
  // name it ("color"), the feature holding its values. A symbolic
  // attribute's values are its feature's Domain (when declared, else open,
  // as a semantic map's region names); a numeric one's are numbers.
  struct Attribute {
    std::string key;
    std::string feature;  // "<TypeName>.<feature>", e.g. "percas.ColorLabels.colors"
    bool numeric = false;
    std::string doc;
  };

  std::vector<View> reads_views;
  std::vector<View> writes_views;
  std::vector<std::string> reads_types;
  std::vector<View> optional_views;
  std::vector<std::string> optional_types;
  std::vector<std::string> writes_types;
  std::vector<Domain> domains;
  std::vector<Attribute> attributes;
  std::vector<Service> services;  // what the engine lends it (Services)
};

// The part of `offered` a step with this contract may use: what it does not
// declare stays null, so an undeclared use shows at once.
Services GrantedServices(const Contract& contract, const Services& offered);

}  // namespace percas
