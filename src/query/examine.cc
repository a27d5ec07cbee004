#include "percas/query/examine.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "percas/annotator/services.h"
#include "percas/engine.h"
#include "percas/error.h"
#include "percas/memory/perceptual_memory.h"
#include "percas/pipeline/pipeline_loader.h"
#include "percas/query/attribute_catalogue.h"
#include "percas/registry.h"
#include "percas/typesystem/object_identity.h"
#include "query/answer_json.h"

namespace percas {
namespace {

using JsonDoc = nlohmann::ordered_json;

// Scenes examined when the last sighting's stamp finds none (a frame
// without a stamp is stored at its storing time): the newest first.
constexpr std::size_t kScenesSearched = 50;

bool HoldsObject(const Hypothesis &h, const std::string &id) {
  for (const auto *identity : h.Select<ObjectIdentity>()) {
    if (identity->object_id == id)
      return true;
  }
  return false;
}

// The first of `scenes` holding the object, with the object's hypothesis
// the only one left in it; false when none holds it.
bool FindSighting(const PerceptualMemory &memory, const Registry &registry,
                  const StoredObject &object,
                  const std::vector<StoredScene> &scenes,
                  std::set<std::string> &tried, DecodedScene &out,
                  std::string &scene_id) {
  for (const StoredScene &s : scenes) {
    if (!tried.insert(s.id).second)
      continue;
    DecodedScene scene = LoadScene(memory, s.id, registry);
    auto &hypotheses = scene.cas.hypotheses();
    const auto it = std::find_if(
        hypotheses.begin(), hypotheses.end(),
        [&](const Hypothesis &h) { return HoldsObject(h, object.id); });
    if (it == hypotheses.end())
      continue;
    // Only this object is examined: the others are not re-annotated.
    std::deque<Hypothesis> kept;
    kept.push_back(std::move(*it));
    hypotheses = std::move(kept);
    out = std::move(scene);
    scene_id = s.id;
    return true;
  }
  return false;
}

// The stored scene of the object's last sighting: by its stamp, else among
// the newest scenes (listed only then).
bool LoadSighting(const PerceptualMemory &memory, const Registry &registry,
                  const StoredObject &object, DecodedScene &out,
                  std::string &scene_id) {
  std::set<std::string> tried;
  if (FindSighting(
          memory, registry, object,
          memory.ListScenes({object.last_seen_ns, object.last_seen_ns, 0}),
          tried, out, scene_id)) {
    return true;
  }
  std::vector<StoredScene> recent = memory.ListScenes();
  std::reverse(recent.begin(), recent.end());
  if (recent.size() > kScenesSearched)
    recent.resize(kScenesSearched);
  return FindSighting(memory, registry, object, recent, tried, out, scene_id);
}

PlanInputs StoredInputs(const Cas &cas) {
  PlanInputs inputs;
  for (std::size_t k = 0; k < PercasEnumNames(View{}).size(); ++k) {
    const View v = static_cast<View>(k);
    if (cas.HasView(v))
      inputs.views.push_back(v);
  }
  std::set<std::string> types;
  for (const auto &a : cas.scene_annotations())
    types.emplace(a.value->type_name());
  for (const auto &h : cas.hypotheses()) {
    for (const auto &a : h.annotations())
      types.emplace(a.value->type_name());
  }
  inputs.types.assign(types.begin(), types.end());
  return inputs;
}

std::string Descriptor(const QueryPlan &plan) {
  // A stored scene: the validator allows what replays of memory hold.
  std::string out = "name: examine\nsource:\n  type: memory\nsteps:\n";
  for (const auto &s : plan.steps)
    out += "  - annotator: " + s.annotator + "\n";
  return out;
}

ObjectMatch AsMatch(const StoredObject &o) {
  ObjectQuery every;
  every.states.clear();
  ObjectQueryResult r = MatchObjects(std::vector<StoredObject>{o}, every);
  return std::move(r.objects.front());
}

// The object an examination is about, once its attributes are known ones.
std::optional<StoredObject> ExaminedObject(const PerceptualMemory &memory,
                                           const AttributeCatalogue &catalogue,
                                           const ExamineRequest &request) {
  for (const auto &key : request.attributes) {
    if (!catalogue.Find(key)) {
      throw ConfigError("unknown attribute '" + key +
                        "' (known: " + catalogue.KeyList() + ")");
    }
  }
  std::optional<StoredObject> object = memory.FindObject(request.object);
  if (!object)
    throw ConfigError("examine: no remembered object '" + request.object + "'");
  return object;
}

} // namespace

ExamineRequest ParseJsonExamine(const std::string &text) {
  JsonDoc doc;
  try {
    doc = JsonDoc::parse(text);
  } catch (const JsonDoc::exception &e) {
    throw ConfigError(std::string("query: not JSON: ") + e.what());
  }
  if (!doc.is_object() || doc.size() != 1 || !doc.contains("examine")) {
    throw ConfigError("query: expected {\"examine\": {\"object\": ID, "
                      "\"attributes\": [...]}}");
  }
  const JsonDoc &body = doc["examine"];
  if (!body.is_object())
    throw ConfigError("query: examine: expected an object");
  ExamineRequest r;
  for (const auto &[key, value] : body.items()) {
    if (key == "object") {
      if (!value.is_string() || value.get<std::string>().empty()) {
        throw ConfigError(
            "query: examine.object: expected an object's identity");
      }
      r.object = value.get<std::string>();
    } else if (key == "attributes") {
      if (!value.is_array() || value.empty())
        throw ConfigError("query: examine.attributes: expected a list of keys");
      for (const auto &a : value) {
        if (!a.is_string())
          throw ConfigError(
              "query: examine.attributes: expected a list of keys");
        r.attributes.push_back(a.get<std::string>());
      }
    } else if (key == "set") {
      if (!value.is_object())
        throw ConfigError("query: examine.set: expected {\"STEP.PARAM\": value, ...}");
      for (const auto &[param, v] : value.items()) {
        if (!v.is_primitive() || v.is_null())
          throw ConfigError("query: examine.set." + param + ": expected a value");
        r.overrides.push_back(param + "=" + (v.is_string() ? v.get<std::string>() : v.dump()));
      }
    } else if (key == "queue") {
      r.via_queue = true;
      if (value.is_boolean()) {
        r.via_queue = value.get<bool>();
      } else if (value.is_object()) {
        for (const auto &[q, v] : value.items()) {
          if (q == "wait_s") {
            if (!v.is_number() || v.get<double>() < 0 || v.get<double>() > 3600)
              throw ConfigError("query: examine.queue.wait_s: expected seconds in [0, 3600]");
            r.wait_s = v.get<double>();
          } else if (q == "priority") {
            if (!v.is_number_integer())
              throw ConfigError("query: examine.queue.priority: expected an integer");
            r.priority = v.get<int>();
          } else {
            throw ConfigError("query: examine.queue." + q + ": unknown key (expected wait_s and priority)");
          }
        }
      } else {
        throw ConfigError("query: examine.queue: expected true or {\"wait_s\": S, \"priority\": P}");
      }
    } else {
      throw ConfigError("query: examine." + key +
                        ": unknown key (expected object, attributes, set and queue)");
    }
  }
  if (r.object.empty())
    throw ConfigError("query: examine: no object given");
  if (r.attributes.empty())
    throw ConfigError("query: examine: no attributes given");
  return r;
}

ExamineResult Examine(PerceptualMemory &memory, const Registry &registry,
                      const AttributeCatalogue &catalogue,
                      const ExamineRequest &request) {
  std::optional<StoredObject> object =
      ExaminedObject(memory, catalogue, request);
  ExamineResult result;
  // What a live frame would need: the fallback plan.
  const auto live_plan = [&] {
    return PlanAttributes(request.attributes, catalogue, registry,
                          PlanInputs{SourceViews(SourceKind::kAuto), {}});
  };
  DecodedScene scene;
  if (!LoadSighting(memory, registry, *object, scene, result.scene)) {
    result.reason =
        "no stored scene holds " + object->id + ": a live frame is needed";
    result.plan = live_plan();
    result.object = AsMatch(*object);
    return result;
  }
  Hypothesis &hypothesis = scene.cas.hypotheses().front();
  result.hypothesis = hypothesis.id();
  try {
    result.plan = PlanAttributes(request.attributes, catalogue, registry,
                                 StoredInputs(scene.cas));
  } catch (const ConfigError &e) {
    result.reason = std::string("the stored scene cannot serve (") + e.what() +
                    "): a live frame is needed";
    result.plan = live_plan();
    result.object = AsMatch(*object);
    return result;
  }
  Engine engine(ParsePipeline(Descriptor(result.plan), "examine", registry,
                              request.overrides),
                registry);
  const FrameResult run = engine.Process(scene.cas);
  for (const auto &f : run.failures)
    result.failures.push_back(f.message);
  for (const auto &f : engine.Close())
    result.failures.push_back(f.message);
  result.from_memory = true;

  std::vector<AttributeSource> sources;
  for (const auto &key : request.attributes) {
    const auto *entry = catalogue.Find(key);
    sources.push_back(
        ParseAttributeSource(key, entry->feature, entry->numeric));
  }
  result.found =
      AttributesOf(scene.cas, scene.cas.hypotheses().front(), sources);
  if (!result.found.empty()) {
    object->attributes = MergeAttributes(object->attributes, result.found);
    memory.PutObject(*object);
  }
  result.object = AsMatch(*object);
  return result;
}

ExamineResult ExamineViaQueue(PerceptualMemory &memory, const Registry &registry,
                              const AttributeCatalogue &catalogue,
                              const PipelineConfig &pipeline,
                              const ExamineRequest &request) {
  std::optional<StoredObject> object =
      ExaminedObject(memory, catalogue, request);
  // The asynchronous steps that declare the attributes asked for.
  std::vector<const StepConfig *> steps;
  std::string async_steps;
  for (const auto &key : request.attributes) {
    bool declared = false;
    for (const auto &step : pipeline.steps) {
      if (!step.async)
        continue;
      for (const auto &a : registry.GetAnnotator(step.annotator).description.contract.attributes) {
        if (a.key != key)
          continue;
        declared = true;
        if (std::find(steps.begin(), steps.end(), &step) == steps.end())
          steps.push_back(&step);
      }
    }
    if (!declared) {
      for (const auto &step : pipeline.steps) {
        if (step.async)
          async_steps += (async_steps.empty() ? "" : ", ") + step.name + " (" + step.annotator + ")";
      }
      throw ConfigError("examine: no asynchronous step of " + pipeline.file + " declares '" + key +
                        "' (its asynchronous steps: " + (async_steps.empty() ? "none" : async_steps) + ")");
    }
  }
  ExamineResult result;
  DecodedScene scene;
  if (!LoadSighting(memory, registry, *object, scene, result.scene)) {
    result.reason = "no stored scene holds " + object->id + ": a live frame is needed";
    result.status = "failed";
    result.object = AsMatch(*object);
    return result;
  }
  result.hypothesis = scene.cas.hypotheses().front().id();
  std::vector<std::string> ids;
  for (const StepConfig *step : steps) {
    JobSpec spec{pipeline.name, step->name, result.scene, object->id, request.priority, true};
    memory.EnqueueJob(spec, SystemClockNs());
    ids.push_back(JobId(spec));
  }
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::microseconds(static_cast<std::int64_t>(request.wait_s * 1e6));
  for (;;) {
    result.jobs.clear();
    bool all_done = true, failed = false;
    for (const auto &id : ids) {
      std::optional<Job> job = memory.FindJob(id);
      if (!job)
        throw Error("examine: job " + id + " vanished from the queue (purged?)");
      all_done &= job->state == JobState::kDone;
      if (job->state == JobState::kQuarantined) {
        failed = true;
        result.failures.push_back(job->spec.step + ": " + job->last_error);
      }
      result.jobs.push_back(std::move(*job));
    }
    if (all_done || failed) {
      result.status = failed ? "failed" : "done";
      break;
    }
    if (std::chrono::steady_clock::now() >= deadline) {
      result.status = "pending";
      result.reason = "queued for the workers of " + pipeline.name + ": not done within " +
                      std::to_string(static_cast<int>(std::ceil(request.wait_s))) +
                      " s (ask again to wait for the same jobs)";
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  object = memory.FindObject(request.object);
  if (!object)
    throw Error("examine: object '" + request.object + "' vanished from the memory");
  result.from_memory = true;
  for (const auto &a : object->attributes) {
    if (std::find(request.attributes.begin(), request.attributes.end(), a.key) != request.attributes.end() &&
        result.status == "done")
      result.found.push_back(a);
  }
  result.object = AsMatch(*object);
  return result;
}

std::string ExamineJson(const ExamineResult &result,
                        const AttributeCatalogue &catalogue,
                        std::int64_t now_ns) {
  ObjectQueryResult one;
  one.objects.push_back(result.object);
  one.examined = 1;
  JsonDoc out = JsonDoc::parse(AnswerJson(one, catalogue, now_ns));
  out["from_memory"] = result.from_memory;
  if (!result.scene.empty())
    out["scene"] = result.scene;
  if (!result.hypothesis.empty())
    out["hypothesis"] = result.hypothesis;
  if (!result.reason.empty())
    out["reason"] = result.reason;
  JsonDoc found = JsonDoc::object();
  for (const auto &a : result.found) {
    found[a.key].push_back(a.numeric() ? JsonDoc(a.number) : JsonDoc(a.value));
  }
  out["found"] = std::move(found);
  out["plan"] = PlanStepsJson(result.plan);
  if (!result.failures.empty())
    out["failures"] = result.failures;
  if (!result.status.empty()) {
    out["status"] = result.status;
    JsonDoc jobs = JsonDoc::array();
    for (const auto &j : result.jobs) {
      JsonDoc job{{"id", j.id}, {"step", j.spec.step}, {"state", std::string(EnumName(j.state))},
                  {"attempts", j.attempts}};
      if (!j.last_error.empty())
        job["error"] = j.last_error;
      if (!j.lease_owner.empty())
        job["worker"] = j.lease_owner;
      jobs.push_back(std::move(job));
    }
    out["jobs"] = std::move(jobs);
  }
  return out.dump(-1, ' ', false, JsonDoc::error_handler_t::replace);
}

} // namespace percas
