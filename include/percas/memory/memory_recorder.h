#pragma once

#include <memory>
#include <string>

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
  // object and step, enqueued once), queued behind the scene.
  std::vector<StepConfig> async_steps;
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
  // Services::put_object).
  void RecordObject(const StoredObject& object);
  // Waits for every queued frame; the counts of stored, spilled and failed.
  AsyncWriterSummary Close();

  const std::string& error() const noexcept { return error_; }
  const std::string& spill_uri() const noexcept { return writer_->spill_uri(); }

 private:
  PerceptualMemory& memory_;
  MemoryRecorderOptions options_;
  std::unique_ptr<AsyncSceneWriter> writer_;
  std::string error_;
  bool closed_ = false;
  AsyncWriterSummary summary_;
};

}  // namespace percas
