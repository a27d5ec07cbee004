#pragma once

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "percas/memory/perceptual_memory.h"

namespace percas {

struct AsyncWriterOptions {
  // Documents waiting for the store. Submit blocks while the queue is full
  // and cannot be spilled, so nothing is ever dropped.
  std::size_t capacity = 16;
  // While the store is unreachable and the queue is full, queued scenes go
  // to this embedded store instead ("" = no spill: Submit waits).
  std::string spill_uri;
  // Closing waits this long for an unreachable store with no spill room
  // before giving up on what is still queued (reported as failed).
  std::chrono::milliseconds close_timeout{30000};
  // Messages for the user: unreachable store, retries, spills, failures.
  std::function<void(const std::string&)> report;
};

struct AsyncWriterSummary {
  std::size_t stored = 0;   // scenes and layers in the target store
  std::size_t spilled = 0;  // scenes in the spill store
  std::size_t failed = 0;   // scenes and layers that could never be stored (reported one by one)
  std::size_t objects_stored = 0;   // object beliefs (SubmitObject) in the target store
  std::size_t objects_spilled = 0;  // ... in the spill store
  std::size_t objects_failed = 0;   // ... never stored
};

// Stores documents on a background thread so that the pipeline does not
// wait for the database. A store that cannot be reached is retried with a
// growing pause (0.1 s up to 2 s); documents stay queued meanwhile and,
// when the queue is full, are spilled to the embedded store. A document
// counts as stored only once a store has acknowledged it; Close waits for
// every submitted document. Object beliefs (identity resolution's writes)
// take the same queue, in order behind the scenes they refer to, so that a
// stalling database stalls neither.
class AsyncSceneWriter {
 public:
  AsyncSceneWriter(PerceptualMemory& target, AsyncWriterOptions options);
  ~AsyncSceneWriter();  // Close()
  AsyncSceneWriter(const AsyncSceneWriter&) = delete;
  AsyncSceneWriter& operator=(const AsyncSceneWriter&) = delete;

  // `jobs` are enqueued in the store the scene went to, once it is there.
  void Submit(EncodedDocument document, std::vector<JobSpec> jobs = {});
  void SubmitObject(StoredObject object);  // PutObject on the writer thread
  AsyncWriterSummary Close();
  const std::string& spill_uri() const noexcept { return options_.spill_uri; }

 private:
  void Run();
  void Report(const std::string& message);
  // A scene, layer or object waiting for the store.
  struct Pending {
    EncodedDocument document;           // scenes and layers
    std::optional<StoredObject> object;  // objects
    std::vector<JobSpec> jobs;           // asynchronous steps' jobs on the document's scene
    bool document_stored = false;        // stored; its jobs are still to be enqueued
    bool spillable() const noexcept {
      return !document_stored && (object || document.kind == EncodedDocument::Kind::kScene);
    }
    std::string name() const { return object ? "object " + object->id : "scene " + document.id; }
  };
  void Enqueue(Pending pending);
  bool SpillFront(std::unique_lock<std::mutex>& lock);
  bool Spill(const Pending& pending);
  void Count(const Pending& pending, std::size_t AsyncWriterSummary::*scenes,
             std::size_t AsyncWriterSummary::*objects, std::size_t n = 1);

  PerceptualMemory& target_;
  AsyncWriterOptions options_;
  std::unique_ptr<PerceptualMemory> spill_;
  std::mutex spill_mutex_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<Pending> queue_;
  bool closing_ = false;
  bool failing_ = false;  // the target is currently unreachable
  AsyncWriterSummary summary_;
  std::thread thread_;
};

}  // namespace percas
