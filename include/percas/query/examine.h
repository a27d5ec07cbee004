#pragma once

#include <string>
#include <vector>

#include "percas/memory/job.h"
#include "percas/memory/object_query.h"
#include "percas/pipeline/pipeline_config.h"
#include "percas/query/query_plan.h"

namespace percas {

class PerceptualMemory;
class Registry;

// `examine`: more about one remembered object, from what memory stored of
// its last sighting instead of a new frame (docs/queries.md#examine).
struct ExamineRequest {
  std::string object;                   // its identity
  std::vector<std::string> attributes;  // attribute keys to (re)compute
  // Parameters of the planned steps, "STEP.PARAM=VALUE" as `percas run
  // --set` takes them; a planned step is named after its annotator
  // ("PsorrAnnotator.library=models.psorr").
  std::vector<std::string> overrides;
  // {"queue": {"wait_s": 10, "priority": 100}}: not run here but enqueued
  // for the workers of an asynchronous pipeline (ExamineViaQueue), and
  // waited for at most wait_s.
  bool via_queue = false;
  double wait_s = 10;
  int priority = 100;
};

struct ExamineResult {
  ObjectMatch object;   // the object after the examination, every attribute with provenance
  QueryPlan plan;       // the steps run on the stored scene, or those a live frame needs
  bool from_memory = false;  // the plan ran on a stored scene (else: `reason`)
  std::string reason;        // why stored data could not serve
  std::string scene;         // the stored scene examined
  std::string hypothesis;    // the object's hypothesis in it
  std::vector<ObjectAttribute> found;  // what the examination annotated
  std::vector<std::string> failures;   // steps that failed, with their messages
  // Through the queue: "done", "pending" (not done within wait_s: ask
  // again, the jobs stay queued) or "failed" (a job quarantined); the jobs
  // as last seen.
  std::string status;
  std::vector<Job> jobs;
};

// {"examine": {"object": "obj-…", "attributes": ["model", "color"],
//  "set": {"PsorrAnnotator.library": "models.psorr"}}}. Throws ConfigError
// naming what is malformed.
ExamineRequest ParseJsonExamine(const std::string& text);

// Finds the stored scene of the object's last sighting and its hypothesis
// there, plans the annotators the attributes need given what that scene
// already holds (PlanAttributes), runs them on that hypothesis alone, and
// stores what they annotate as the object's attributes, so that the next
// detect sees them. When no stored scene holds the object, or the plan
// needs something stored data lacks, nothing runs: the result says why
// and carries the plan a live frame would need. Throws ConfigError for an
// unknown object or attribute.
ExamineResult Examine(PerceptualMemory& memory, const Registry& registry, const AttributeCatalogue& catalogue,
                      const ExamineRequest& request);

// `examine` through the job queue: finds the object's last stored
// sighting, enqueues (at the request's priority) a job for each of
// `pipeline`'s asynchronous steps whose annotator declares one of the
// attributes, on that scene and object, and polls until they are done,
// one quarantined, or wait_s passed. A worker running `pipeline` does the
// work (percas worker); its results reach the object as a worker's always
// do. Enqueueing is idempotent: asking again waits for the same jobs.
// Throws ConfigError for an unknown object or attribute, or an attribute
// no asynchronous step of `pipeline` declares.
ExamineResult ExamineViaQueue(PerceptualMemory& memory, const Registry& registry, const AttributeCatalogue& catalogue,
                              const PipelineConfig& pipeline, const ExamineRequest& request);

// The result as one JSON document: {"objects": [the object], "examined": 1,
// "from_memory": true, "scene": …, "found": {...}, "plan": [...]} (the
// object as AnswerJson writes it; "reason" when a live frame is needed).
std::string ExamineJson(const ExamineResult& result, const AttributeCatalogue& catalogue, std::int64_t now_ns);

}  // namespace percas
