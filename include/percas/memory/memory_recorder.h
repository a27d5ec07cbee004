#pragma once

#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "percas/engine.h"
#include "percas/memory/async_scene_writer.h"
#include "percas/memory/perceptual_memory.h"

namespace percas {

struct MemoryRecorderOptions {
  std::string pipeline;       // stored with each scene (SceneInfo)
  std::string pipeline_file;
  SceneCodecOptions codec;    // which derived views are stored besides the sensor's
  AsyncWriterOptions writer;  // see DefaultWriterOptions
  // The pipeline's asynchronous steps: each stored scene gets their jobs
  // (every_scene), or one per object it shows (new_object; a job per
  // object and step, enqueued once), or one per object it shows changed
  // (changed_object), queued behind the scene.
  std::vector<StepConfig> async_steps;
  // changed_object: an object whose belief (RecordObject) moved farther
  // than this since its last one, or whose state or a symbolic attribute
  // (colour, shape, size, location, model, ...) differs. Numbers (a
  // volume) are left out: they change with every sighting.
  double changed_object_move_m = 0.05;
  // ... and holds the change over this many beliefs in a row: an attribute
  // that flickers for one sighting (a small sphere once taken for a box)
  // makes no job.
  int changed_object_confirmations = 2;
};

// Writer settings that suit a store: the embedded store keeps one frame in
// flight (a crash loses at most that one); a server queues 64 and spills to
// an embedded file while it is unreachable.
AsyncWriterOptions DefaultWriterOptions(const PerceptualMemory& memory,
                                        const std::string& spill_uri = "percas-spill.db");

// Records every analysed frame of a run into a perceptual memory on a
// background writer: the library's sink for RunPipeline, chained into its
// FrameCallback. A scene replayed from this same memory gets its additions
// as a layer; any other frame becomes a new scene. The first frame that
// cannot be encoded stops recording (error() says why) rather than leaving
// silent gaps; what was stored stays stored.
class MemoryRecorder {
 public:
  MemoryRecorder(PerceptualMemory& memory, MemoryRecorderOptions options);
  ~MemoryRecorder();
  MemoryRecorder(const MemoryRecorder&) = delete;
  MemoryRecorder& operator=(const MemoryRecorder&) = delete;

  // Encodes the frame in the calling (pipeline) thread and queues it.
  void Record(const Cas& cas, const FrameResult& result);
  // Queues an object belief behind the frames recorded so far (the run's
  // Services::put_object). With a changed_object step, the belief is
  // compared with the last one of the run (the first time, with the one
  // the memory holds); a change makes a job on the next recorded scene
  // that shows the object.
  void RecordObject(const StoredObject& object);
  // Waits for every queued frame; the counts of stored, spilled and failed.
  AsyncWriterSummary Close();

  const std::string& error() const noexcept { return error_; }
  const std::string& spill_uri() const noexcept { return writer_->spill_uri(); }

 private:
  PerceptualMemory& memory_;
  MemoryRecorderOptions options_;
  std::unique_ptr<AsyncSceneWriter> writer_;
  struct Belief {
    std::string state;
    std::vector<std::pair<std::string, std::string>> symbols;  // sorted
    std::optional<Eigen::Vector3d> position;
  };
  static Belief BeliefOf(const StoredObject& object);
  bool Changed(const Belief& before, const Belief& now) const;
  // Per object of this run: the belief last reported (or first seen) and a
  // change waiting for its confirmations.
  struct Watched {
    Belief reported;
    std::optional<Belief> pending;
    int confirmations = 0;
  };
  void Watch(const std::string& id, Belief now);
  bool watch_changes_ = false;
  std::map<std::string, Watched> watched_;
  std::set<std::string> changed_;              // since the last Record
  std::string error_;
  bool closed_ = false;
  AsyncWriterSummary summary_;
};

}  // namespace percas
