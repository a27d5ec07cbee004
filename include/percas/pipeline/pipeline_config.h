#pragma once

#include <string>
#include <vector>

#include "percas/annotator/parameter.h"
#include "percas/types/enum_names.h"

namespace percas {

// Where in a descriptor a value came from, for error messages.
struct SourceLocation {
  std::string file;
  int line = 0;    // 1-based; 0 when unknown (e.g. a --set override)
  int column = 0;  // 1-based
  std::string ToString() const;  // "pipelines/x.yaml:12:5"
};

// What happens to a frame when a step fails on it.
enum class OnError {
  kContinue,   // log it, run the remaining steps on the frame
  kDropFrame,  // skip the rest of this frame, go on with the next
  kStop,       // stop the run
};
PERCAS_ENUM_NAMES(OnError, "continue", "drop_frame", "stop")

// Where frames come from. kAuto: the input decides (DetectSourceKind).
enum class SourceKind { kAuto, kPcd, kRgbd, kMemory };
PERCAS_ENUM_NAMES(SourceKind, "auto", "pcd", "rgbd", "memory")

struct SourceConfig {
  SourceKind type = SourceKind::kAuto;
  std::string path;          // default input; the CLI's --input replaces it
  bool stop_on_error = false;  // a frame that cannot be read stops the run
  SourceLocation location;
};

// When an asynchronous step's job is enqueued (docs/workers.md): for every
// stored scene; once per object, on the scene that first shows it; or for
// an object on each scene that shows it changed (its state, a symbolic
// attribute, or its place).
enum class AsyncTrigger { kEveryScene, kNewObject, kChangedObject };
PERCAS_ENUM_NAMES(AsyncTrigger, "every_scene", "new_object", "changed_object")

struct StepConfig {
  std::string name;       // unique in the pipeline; defaults to the annotator name
  std::string annotator;  // registered name
  ParamValues params;     // only those given; the rest keep their defaults
  OnError on_error = OnError::kContinue;
  // An asynchronous step does not run in the frame loop: the run enqueues
  // a job in the memory per trigger, and `percas worker` runs it on the
  // stored scene. Its reads are what the memory stores; nothing reads its
  // writes in the loop.
  bool async = false;
  AsyncTrigger trigger = AsyncTrigger::kEveryScene;
  int priority = 0;  // higher runs first
  SourceLocation location;
};

// A validated pipeline descriptor.
struct PipelineConfig {
  std::string file;
  std::string name;
  std::string description;
  SourceConfig source;
  std::vector<StepConfig> steps;
  // Perceptual memory every analysed frame is stored in (a URI for
  // OpenMemory); empty: none. `percas run --memory` overrides it.
  std::string memory;
  // Derived per-point views stored besides what the sensor gave (normals,
  // labels); by default they are rebuilt on replay (docs/memory.md).
  bool memory_store_normals = false;
  bool memory_store_labels = false;
};

}  // namespace percas
