#include "percas/memory/memory_recorder.h"

#include <algorithm>

#include "memory_uri.h"
#include "percas/error.h"
#include "percas/typesystem/object_identity.h"

namespace percas {

AsyncWriterOptions DefaultWriterOptions(const PerceptualMemory& memory, const std::string& spill_uri) {
  AsyncWriterOptions options;
  const bool server = IsMongoUri(memory.uri());
  options.capacity = server ? 64 : 1;
  options.spill_uri = server ? spill_uri : "";
  return options;
}

MemoryRecorder::MemoryRecorder(PerceptualMemory& memory, MemoryRecorderOptions options)
    : memory_(memory), options_(std::move(options)) {
  writer_ = std::make_unique<AsyncSceneWriter>(memory_, options_.writer);
  for (const auto& step : options_.async_steps) watch_changes_ |= step.trigger == AsyncTrigger::kChangedObject;
}

MemoryRecorder::Belief MemoryRecorder::BeliefOf(const StoredObject& object) {
  Belief b;
  b.state = object.state;
  for (const auto& a : object.attributes) {
    if (!a.value.empty()) b.symbols.emplace_back(a.key, a.value);
  }
  std::sort(b.symbols.begin(), b.symbols.end());
  b.symbols.erase(std::unique(b.symbols.begin(), b.symbols.end()), b.symbols.end());
  if (!object.pose.frame.empty()) b.position = object.pose.position;
  return b;
}

bool MemoryRecorder::Changed(const Belief& before, const Belief& now) const {
  if (before.state != now.state || before.symbols != now.symbols) return true;
  // Poses in different frames (a run with camera poses after one without)
  // are not compared; the frame itself is not a change of the object.
  return before.position && now.position && (*before.position - *now.position).norm() > options_.changed_object_move_m;
}

MemoryRecorder::~MemoryRecorder() { Close(); }

void MemoryRecorder::Record(const Cas& cas, const FrameResult& result) {
  if (!error_.empty() || closed_) return;
  try {
    SceneInfo info;
    info.pipeline = options_.pipeline;
    info.pipeline_file = options_.pipeline_file;
    info.timings = result.timings;
    EncodedDocument document = cas.origin() && cas.origin()->memory == memory_.uri()
                                   ? EncodeLayerDocument(cas, std::move(info))
                                   : EncodeSceneDocument(cas, std::move(info), options_.codec);
    const std::string scene_id = document.kind == EncodedDocument::Kind::kLayer ? document.scene_id : document.id;
    std::vector<JobSpec> jobs;
    for (const StepConfig& step : options_.async_steps) {
      JobSpec job{options_.pipeline, step.name, scene_id, "", step.priority};
      if (step.trigger == AsyncTrigger::kEveryScene) {
        jobs.push_back(job);
        continue;
      }
      job.per_scene = step.trigger == AsyncTrigger::kChangedObject;
      for (const Hypothesis& h : cas.hypotheses()) {
        for (const auto* identity : h.Select<ObjectIdentity>()) {
          if (job.per_scene && !changed_.count(identity->object_id)) continue;
          job.object_id = identity->object_id;
          jobs.push_back(job);
        }
      }
    }
    // A change of an object this scene does not show (now occluded or gone)
    // has nothing to look at: it is not carried to a later scene.
    changed_.clear();
    writer_->Submit(std::move(document), std::move(jobs));
  } catch (const Error& e) {
    error_ = e.what();
    if (options_.writer.report) options_.writer.report(error_ + " (no further frames are stored)");
  }
}

void MemoryRecorder::RecordObject(const StoredObject& object) {
  if (closed_) throw Error("object " + object.id + ": the memory recorder is closed");
  if (watch_changes_) Watch(object.id, BeliefOf(object));
  writer_->SubmitObject(object);
}

void MemoryRecorder::Watch(const std::string& id, Belief now) {
  auto it = watched_.find(id);
  if (it == watched_.end()) {
    // Known from an earlier run: compared with what the memory holds. A new
    // object is new_object's, not a change.
    const auto stored = memory_.FindObject(id);
    it = watched_.emplace(id, Watched{stored ? BeliefOf(*stored) : now, std::nullopt, 0}).first;
  }
  Watched& w = it->second;
  if (!Changed(w.reported, now)) {
    w.pending.reset();  // back to what was reported: a flicker
    return;
  }
  if (w.pending && !Changed(*w.pending, now)) {
    ++w.confirmations;
  } else {
    w.confirmations = 1;
  }
  w.pending = now;
  if (w.confirmations >= std::max(1, options_.changed_object_confirmations)) {
    changed_.insert(id);
    w.reported = std::move(now);
    w.pending.reset();
  }
}

AsyncWriterSummary MemoryRecorder::Close() {
  if (!closed_) {
    closed_ = true;
    summary_ = writer_->Close();
  }
  return summary_;
}

}  // namespace percas
