#pragma once

#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "percas/memory/perceptual_memory.h"
#include "percas/query/attribute_catalogue.h"

namespace percas::test {

// The attributes RandomObjects gives, as annotators would declare them.
inline AttributeCatalogue RandomObjectsCatalogue() {
  AttributeCatalogue c;
  c.Add({"color",
         "percas.ColorLabels.colors",
         "ColorAnnotator",
         "",
         false,
         true,
         {"red", "green", "blue", "white"}});
  c.Add({"shape",
         "percas.ShapeLabel.shape",
         "ShapeAnnotator",
         "",
         false,
         false,
         {"box", "cylinder", "sphere"}});
  c.Add({"location",
         "percas.SemanticLocation.location",
         "SemanticLocation",
         "",
         false,
         false,
         {}});
  c.Add({"volume_l",
         "percas.SizeLabel.volume_litres",
         "GeometryAnnotator",
         "",
         true,
         false,
         {}});
  return c;
}

// A memory of `n` objects with random attributes, states and times.
inline std::vector<StoredObject> RandomObjects(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const std::vector<std::string> colors = {"red", "green", "blue", "white"},
                                 shapes = {"box", "cylinder", "sphere"},
                                 states = {"present", "occluded", "gone"},
                                 places = {"table", "shelf"};
  std::vector<StoredObject> out;
  for (int i = 0; i < n; ++i) {
    StoredObject o;
    char id[32];
    std::snprintf(id, sizeof id, "obj-%05d", i);
    o.id = id;
    o.state = states[rng() % 3];
    o.first_seen_ns = static_cast<std::int64_t>(rng() % 1000);
    o.last_seen_ns = o.first_seen_ns + static_cast<std::int64_t>(rng() % 1000);
    o.pose.frame = "world";
    o.pose.position = Eigen::Vector3d(0.1 * i, 0, 0.8);
    // Not from rng: the attributes stay what they were before extents.
    o.pose.extent = Eigen::Vector3d(0.08 + 0.01 * (i % 5), 0.06, 0.1 + 0.02 * (i % 3));
    const auto attribute = [&](std::string key, std::string value,
                               double number) {
      ObjectAttribute a;
      a.key = std::move(key);
      a.value = std::move(value);
      a.number = number;
      a.confidence = static_cast<float>(
          0.5 + 0.5 * static_cast<double>(rng() % 100) / 100);
      a.stamp_ns = o.last_seen_ns;
      o.attributes.push_back(a);
    };
    attribute("color", colors[rng() % 4], NAN);
    if (rng() % 3 == 0)
      attribute("color", colors[rng() % 4], NAN);
    if (rng() % 5)
      attribute("shape", shapes[rng() % 3], NAN);
    attribute("location", places[rng() % 2], NAN);
    attribute("volume_l", "", static_cast<double>(rng() % 200) / 100);
    out.push_back(std::move(o));
  }
  return out;
}

} // namespace percas::test
