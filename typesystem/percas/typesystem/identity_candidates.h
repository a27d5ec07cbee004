#pragma once

#include <string>
#include <vector>

#include "percas/types/feature_structure.h"

namespace percas {

// Written beside percas.ObjectIdentity when the resolution was not sure:
// look-alikes away from their places, or a close second match. Readers
// that need certainty (a query, a grasp) see the alternatives instead of a
// silently minted identity.
struct IdentityCandidates : FeatureStructureOf<IdentityCandidates> {
  static constexpr std::string_view kTypeName = "percas.IdentityCandidates";
  static constexpr int kTypeVersion = 1;
  static constexpr std::string_view kTypeDoc =
      "The remembered objects a hypothesis may also be, with their probabilities, when identity resolution was "
      "ambiguous (look-alikes away from their places, a close second match).";

  std::vector<std::string> object_ids;
  std::vector<float> probabilities;
  float new_probability = 0;

  void Serialize(FeatureVisitor& v) {
    v("object_ids", object_ids, "ids of the remembered objects it may be, most probable first");
    v("probabilities", probabilities, "probability of each, same order");
    v("new_probability", new_probability, "probability that it is none of them (an object not seen before)");
  }
};

}  // namespace percas
