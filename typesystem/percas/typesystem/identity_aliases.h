#pragma once

#include <string>
#include <vector>

#include "percas/types/feature_structure.h"

namespace percas {

// Written beside percas.ObjectIdentity when the object was known under
// other identities before they were found to be it (a late merge): a
// reader holding one of those ids learns which object it names now.
struct IdentityAliases : FeatureStructureOf<IdentityAliases> {
  static constexpr std::string_view kTypeName = "percas.IdentityAliases";
  static constexpr int kTypeVersion = 1;
  static constexpr std::string_view kTypeDoc =
      "The identities a hypothesis's object was known by before identity resolution found them to be it (late "
      "merges, oldest first); earlier scenes carry them in their percas.ObjectIdentity.";

  std::vector<std::string> object_ids;

  void Serialize(FeatureVisitor& v) { v("object_ids", object_ids, "the former identities, oldest first"); }
};

}  // namespace percas
