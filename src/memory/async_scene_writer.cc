#include "percas/memory/async_scene_writer.h"

#include <algorithm>
#include <chrono>
#include <optional>

#include "percas/annotator/services.h"
#include "percas/error.h"

namespace percas {

AsyncSceneWriter::AsyncSceneWriter(PerceptualMemory& target, AsyncWriterOptions options)
    : target_(target), options_(std::move(options)) {
  if (options_.capacity == 0) options_.capacity = 1;
  thread_ = std::thread([this] { Run(); });
}

AsyncSceneWriter::~AsyncSceneWriter() { Close(); }

void AsyncSceneWriter::Report(const std::string& message) {
  if (options_.report) options_.report(message);
}

void AsyncSceneWriter::Submit(EncodedDocument document, std::vector<JobSpec> jobs) {
  Enqueue(Pending{std::move(document), std::nullopt, std::move(jobs)});
}

void AsyncSceneWriter::SubmitObject(StoredObject object) { Enqueue(Pending{{}, std::move(object), {}}); }

void AsyncSceneWriter::Enqueue(Pending pending) {
  std::unique_lock lock(mutex_);
  while (queue_.size() >= options_.capacity) {
    // Full while the target is down: make room in the spill store.
    if (failing_ && SpillFront(lock)) continue;
    changed_.wait(lock);
  }
  queue_.push_back(std::move(pending));
  changed_.notify_all();
}

void AsyncSceneWriter::Count(const Pending& pending, std::size_t AsyncWriterSummary::*scenes,
                             std::size_t AsyncWriterSummary::*objects, std::size_t n) {
  summary_.*(pending.object ? objects : scenes) += n;
}

// Moves the oldest queued scene or object to the spill store (with the
// lock released while writing). False when there is nothing it may spill
// (a layer belongs beside its scene in the target).
bool AsyncSceneWriter::SpillFront(std::unique_lock<std::mutex>& lock) {
  if (options_.spill_uri.empty()) return false;
  auto it = std::find_if(queue_.begin(), queue_.end(), [](const Pending& p) { return p.spillable(); });
  if (it == queue_.end()) return false;
  Pending pending = std::move(*it);
  queue_.erase(it);
  lock.unlock();
  const bool spilled = Spill(pending);
  lock.lock();
  if (spilled) {
    Count(pending, &AsyncWriterSummary::spilled, &AsyncWriterSummary::objects_spilled);
  } else {
    queue_.push_front(std::move(pending));  // keep it: nothing is dropped
  }
  changed_.notify_all();
  return spilled;
}

// Called without the lock; only the writer thread or a blocked Submit spill,
// one at a time (spill_mutex_).
bool AsyncSceneWriter::Spill(const Pending& pending) {
  std::lock_guard guard(spill_mutex_);
  try {
    if (!spill_) {
      spill_ = OpenMemory(options_.spill_uri);
      Report(target_.uri() + " is unreachable: spilling waiting scenes to " + spill_->uri());
    }
    if (pending.object) {
      spill_->PutObject(*pending.object);
    } else {
      spill_->StoreEncoded(pending.document);
      // The jobs stay with their scene: a worker on the spill file runs them.
      const std::int64_t now = SystemClockNs();
      for (const auto& job : pending.jobs) spill_->EnqueueJob(job, now);
    }
    return true;
  } catch (const Error& e) {
    Report("spilling to " + options_.spill_uri + " failed: " + e.what());
    return false;
  }
}

void AsyncSceneWriter::Run() {
  auto pause = std::chrono::milliseconds(100);
  std::optional<Pending> current;  // taken from the queue, not yet stored
  std::chrono::steady_clock::time_point failing_since;
  std::unique_lock lock(mutex_);
  for (;;) {
    if (!current) {
      changed_.wait(lock, [&] { return closing_ || !queue_.empty(); });
      if (queue_.empty()) return;  // closing and drained
      current = std::move(queue_.front());
      queue_.pop_front();
      changed_.notify_all();
    }
    lock.unlock();
    bool stored = false, permanent = false;
    std::string error;
    try {
      if (current->object) {
        target_.PutObject(*current->object);
      } else {
        // Stored once; a failure enqueueing its jobs retries only those
        // (enqueueing is idempotent).
        if (!current->document_stored) target_.StoreEncoded(current->document);
        current->document_stored = true;
        const std::int64_t now = SystemClockNs();
        for (const auto& job : current->jobs) target_.EnqueueJob(job, now);
      }
      stored = true;
    } catch (const IoError& e) {
      error = e.what();
    } catch (const Error& e) {
      error = e.what();
      permanent = true;
    }
    lock.lock();
    if (stored || permanent) {
      if (stored) {
        Count(*current, &AsyncWriterSummary::stored, &AsyncWriterSummary::objects_stored);
        if (failing_) Report(target_.uri() + " is reachable again");
        failing_ = false;
        pause = std::chrono::milliseconds(100);
      } else {
        Count(*current, &AsyncWriterSummary::failed, &AsyncWriterSummary::objects_failed);
        Report(current->name() + " cannot be stored: " + error);
      }
      current.reset();
      changed_.notify_all();
      continue;
    }
    if (!failing_) {
      Report(error + " (retrying; scenes are kept queued)");
      failing_since = std::chrono::steady_clock::now();
    }
    failing_ = true;
    changed_.notify_all();
    if (closing_) {
      // Nobody submits any more: spill what was never sent. The document in
      // hand may have reached the server before its acknowledgement was
      // lost, so it is retried until the close timeout, and only then spilled.
      while (SpillFront(lock)) {
      }
      if (std::chrono::steady_clock::now() - failing_since > options_.close_timeout) {
        if (current->spillable() && !options_.spill_uri.empty()) {
          lock.unlock();
          const bool spilled = Spill(*current);
          lock.lock();
          if (spilled) {
            Count(*current, &AsyncWriterSummary::spilled, &AsyncWriterSummary::objects_spilled);
            Report(current->name() + " was spilled after its write to " + target_.uri() +
                   " timed out; it may be in both stores (same id)");
            current.reset();
            continue;
          }
        }
        std::size_t lost_objects = current->object ? 1 : 0;
        for (const Pending& p : queue_) lost_objects += p.object ? 1 : 0;
        const std::size_t lost = 1 + queue_.size() - lost_objects;
        summary_.failed += lost;
        summary_.objects_failed += lost_objects;
        Report(std::to_string(lost) + " scenes and " + std::to_string(lost_objects) +
               " object beliefs were not stored: " + target_.uri() + " stayed unreachable");
        queue_.clear();
        return;
      }
    }
    changed_.wait_for(lock, pause);
    pause = std::min(pause * 2, std::chrono::milliseconds(2000));
  }
}
AsyncWriterSummary AsyncSceneWriter::Close() {
  {
    std::lock_guard lock(mutex_);
    closing_ = true;
    changed_.notify_all();
  }
  if (thread_.joinable()) thread_.join();
  std::lock_guard lock(mutex_);
  return summary_;
}

}  // namespace percas
