#pragma once

#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "percas/memory/perceptual_memory.h"

// Remembered objects as a long-lived robot's memory holds them, for the
// benchmarks that fill a memory (queries, the web browser).
namespace percas::bench {

inline const std::vector<std::string> kColors = {"red", "yellow", "green", "cyan", "blue", "magenta", "white", "black", "grey"};
inline const std::vector<std::string> kShapes = {"box", "cylinder", "sphere", "flat", "other"};
inline const std::vector<std::string> kSizes = {"small", "medium", "large"};

// Mostly gone (a long-lived robot has seen many objects leave), some
// occluded, a tenth present; 1-2 colours, a shape for most, a size and a
// volume, a region of 20 for most, a model for a few.
inline StoredObject MakeObject(int i, std::mt19937_64& rng) {
  StoredObject o;
  char id[32];
  std::snprintf(id, sizeof id, "obj-%08d", i);
  o.id = id;
  const int s = static_cast<int>(rng() % 10);
  o.state = s == 0 ? "present" : s < 3 ? "occluded" : "gone";
  o.first_seen_ns = 1'700'000'000'000'000'000 + static_cast<std::int64_t>(i) * 1'000'000'000;
  o.last_seen_ns = o.first_seen_ns + static_cast<std::int64_t>(rng() % 3600) * 1'000'000'000;
  o.pose.frame = "world";
  o.pose.position = Eigen::Vector3d(static_cast<double>(rng() % 1000) / 100, static_cast<double>(rng() % 1000) / 100, 0.8);
  const auto add = [&](const std::string& key, const std::string& value, double number) {
    ObjectAttribute a;
    a.key = key;
    a.value = value;
    a.number = number;
    a.confidence = static_cast<float>(0.5 + static_cast<double>(rng() % 50) / 100);
    a.annotator = key;
    a.stamp_ns = o.last_seen_ns;
    o.attributes.push_back(std::move(a));
  };
  add("color", kColors[rng() % kColors.size()], NAN);
  if (rng() % 3 == 0) add("color", kColors[rng() % kColors.size()], NAN);
  if (rng() % 10) add("shape", kShapes[rng() % kShapes.size()], NAN);
  add("size", kSizes[rng() % kSizes.size()], NAN);
  add("volume_l", "", static_cast<double>(rng() % 3000) / 1000);
  if (rng() % 5) add("location", "region_" + std::to_string(rng() % 20), NAN);
  if (rng() % 20 == 0) add("model", "model_" + std::to_string(rng() % 50), NAN);
  return o;
}

}  // namespace percas::bench
