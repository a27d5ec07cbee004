#include "percas/memory/memory_recorder.h"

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
      for (const Hypothesis& h : cas.hypotheses()) {
        for (const auto* identity : h.Select<ObjectIdentity>()) {
          job.object_id = identity->object_id;
          jobs.push_back(job);
        }
      }
    }
    writer_->Submit(std::move(document), std::move(jobs));
  } catch (const Error& e) {
    error_ = e.what();
    if (options_.writer.report) options_.writer.report(error_ + " (no further frames are stored)");
  }
}

void MemoryRecorder::RecordObject(const StoredObject& object) {
  if (closed_) throw Error("object " + object.id + ": the memory recorder is closed");
  writer_->SubmitObject(object);
}

AsyncWriterSummary MemoryRecorder::Close() {
  if (!closed_) {
    closed_ = true;
    summary_ = writer_->Close();
  }
  return summary_;
}

}  // namespace percas
