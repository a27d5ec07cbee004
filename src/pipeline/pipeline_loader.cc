#include "percas/pipeline/pipeline_loader.h"

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include "memory/memory_uri.h"
#include "percas/error.h"
#include "percas/memory/perceptual_memory.h"
#include "percas/registry.h"

namespace percas {
namespace {

// Error context: where a YAML node came from and the key path leading to it.
struct Context {
  std::string file;
  std::string key;  // "steps[1].params.min_depth"
  // False for text that is not a file (a --set value): its YAML marks
  // would point into the value, not into anything the user can open.
  bool has_positions = true;

  Context Child(const std::string& k) const { return {file, key.empty() ? k : key + "." + k, has_positions}; }
  Context Index(std::size_t i) const { return {file, key + "[" + std::to_string(i) + "]", has_positions}; }

  SourceLocation Where(const YAML::Node& node) const {
    SourceLocation loc{file, 0, 0};
    if (has_positions && node.IsDefined()) {
      const auto mark = node.Mark();
      if (!mark.is_null()) {
        loc.line = mark.line + 1;
        loc.column = mark.column + 1;
      }
    }
    return loc;
  }
  [[noreturn]] void Fail(const YAML::Node& node, const std::string& message) const {
    throw ConfigError(Where(node).ToString() + ": " + (key.empty() ? "" : key + ": ") + message);
  }
};

std::string Quote(const YAML::Node& node) {
  if (node.IsScalar()) return "'" + node.Scalar() + "'";
  if (node.IsSequence()) return "a list";
  if (node.IsMap()) return "a mapping";
  return "nothing";
}

// Rejects keys outside `allowed` and returns nothing; names the first unknown.
void CheckKeys(const YAML::Node& map, const Context& ctx, const std::set<std::string>& allowed) {
  if (!map.IsMap()) ctx.Fail(map, "expected a mapping, got " + Quote(map));
  std::set<std::string> seen;
  for (const auto& kv : map) {
    if (!kv.first.IsScalar()) ctx.Fail(kv.first, "a key must be a name, got " + Quote(kv.first));
    const auto key = kv.first.as<std::string>();
    // yaml-cpp keeps the first of two equal keys; the user meant one of them.
    if (!seen.insert(key).second) ctx.Child(key).Fail(kv.first, "key '" + key + "' is given twice");
    if (!allowed.count(key)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      ctx.Child(key).Fail(kv.first, "unknown key '" + key + "' (allowed: " + list + ")");
    }
  }
}

std::string ScalarString(const YAML::Node& node, const Context& ctx) {
  if (!node.IsScalar()) ctx.Fail(node, "expected a text value, got " + Quote(node));
  return node.Scalar();
}

bool IsPlain(const YAML::Node& node) { return node.Tag() != "!"; }  // "!" marks quoted scalars

bool ParseBool(const YAML::Node& node, const Context& ctx) {
  if (node.IsScalar() && IsPlain(node)) {
    if (node.Scalar() == "true") return true;
    if (node.Scalar() == "false") return false;
  }
  ctx.Fail(node, "expected true or false, got " + Quote(node));
}

std::int64_t ParseInt(const YAML::Node& node, const Context& ctx) {
  static const std::regex kInteger("[-+]?[0-9]+");
  if (node.IsScalar() && IsPlain(node) && std::regex_match(node.Scalar(), kInteger)) {
    errno = 0;
    char* end = nullptr;
    const long long v = std::strtoll(node.Scalar().c_str(), &end, 10);
    if (errno == 0) return v;
    ctx.Fail(node, "integer " + Quote(node) + " is out of range");
  }
  ctx.Fail(node, "expected an integer, got " + Quote(node));
}

double ParseDouble(const YAML::Node& node, const Context& ctx) {
  static const std::regex kNumber("[-+]?([0-9]+\\.?[0-9]*|\\.[0-9]+)([eE][-+]?[0-9]+)?");
  if (node.IsScalar() && IsPlain(node) && std::regex_match(node.Scalar(), kNumber)) {
    return std::strtod(node.Scalar().c_str(), nullptr);
  }
  ctx.Fail(node, "expected a number, got " + Quote(node));
}

ParamValue ParseParamNode(const ParamDecl& decl, const YAML::Node& node, const Context& ctx) {
  if (!node.IsDefined() || node.IsNull()) {
    ctx.Fail(node, "has no value (expected " + std::string(ParamTypeName(decl.type)) + ")");
  }
  ParamValue value;
  switch (decl.type) {
    case ParamType::kBool: value = ParseBool(node, ctx); break;
    case ParamType::kInt: value = ParseInt(node, ctx); break;
    case ParamType::kDouble: value = ParseDouble(node, ctx); break;
    case ParamType::kString: value = ScalarString(node, ctx); break;
    case ParamType::kDoubleList:
    case ParamType::kStringList: {
      if (!node.IsSequence()) ctx.Fail(node, "expected a list, got " + Quote(node));
      if (decl.type == ParamType::kDoubleList) {
        std::vector<double> list;
        for (std::size_t i = 0; i < node.size(); ++i) list.push_back(ParseDouble(node[i], ctx.Index(i)));
        value = std::move(list);
      } else {
        std::vector<std::string> list;
        for (std::size_t i = 0; i < node.size(); ++i) list.push_back(ScalarString(node[i], ctx.Index(i)));
        value = std::move(list);
      }
      break;
    }
  }
  const auto why = CheckParamValue(decl, value);
  if (!why.empty()) ctx.Fail(node, why);
  return value;
}

ParamValues ParseParamMap(const AnnotatorDescription& annotator, const YAML::Node& params,
                          const Context& ctx) {
  ParamValues values;
  if (!params.IsDefined() || params.IsNull()) return values;
  if (!params.IsMap()) ctx.Fail(params, "expected a mapping of parameters, got " + Quote(params));
  for (const auto& kv : params) {
    if (!kv.first.IsScalar()) ctx.Fail(kv.first, "a parameter name must be a name, got " + Quote(kv.first));
    const auto name = kv.first.as<std::string>();
    const auto* decl = annotator.FindParam(name);
    const auto key_ctx = ctx.Child(name);
    if (values.count(name)) key_ctx.Fail(kv.first, "parameter '" + name + "' is given twice");
    if (!decl) {
      std::string list;
      for (const auto& p : annotator.params) list += (list.empty() ? "" : ", ") + p.name;
      key_ctx.Fail(kv.first, "annotator " + annotator.name + " has no parameter '" + name + "'" +
                                 (list.empty() ? " (it takes none)" : " (it has: " + list + ")"));
    }
    // A null value has no position of its own: point at its key.
    if (kv.second.IsNull()) key_ctx.Fail(kv.first, "has no value (expected " + std::string(ParamTypeName(decl->type)) + ")");
    values[name] = ParseParamNode(*decl, kv.second, key_ctx);
  }
  return values;
}

OnError ParseOnError(const YAML::Node& node, const Context& ctx) {
  const auto text = ScalarString(node, ctx);
  const auto& names = PercasEnumNames(OnError{});
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == text) return static_cast<OnError>(i);
  }
  ctx.Fail(node, "'" + text + "' is not one of continue, drop_frame, stop");
}

std::string Joined(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& i : items) out += (out.empty() ? "" : ", ") + i;
  return out;
}

void ApplyOverride(PipelineConfig& config, const Registry& registry, const std::string& text) {
  const std::string where = "--set " + text;
  const auto eq = text.find('=');
  const auto dot = text.find('.');
  if (eq == std::string::npos || dot == std::string::npos || dot > eq || dot == 0 || dot + 1 == eq) {
    throw ConfigError(where + ": expected STEP.PARAM=VALUE");
  }
  const auto step_name = text.substr(0, dot);
  const auto param = text.substr(dot + 1, eq - dot - 1);
  auto step = std::find_if(config.steps.begin(), config.steps.end(),
                           [&](const StepConfig& s) { return s.name == step_name; });
  if (step == config.steps.end()) {
    std::vector<std::string> names;
    for (const auto& s : config.steps) names.push_back(s.name);
    throw ConfigError(where + ": pipeline " + config.file + " has no step '" + step_name +
                      "' (steps: " + Joined(names) + ")");
  }
  const auto& description = registry.GetAnnotator(step->annotator).description;
  const auto* decl = description.FindParam(param);
  if (!decl) {
    std::vector<std::string> names;
    for (const auto& p : description.params) names.push_back(p.name);
    throw ConfigError(where + ": annotator " + description.name + " has no parameter '" + param +
                      "' (it has: " + Joined(names) + ")");
  }
  YAML::Node value;
  try {
    value = YAML::Load(text.substr(eq + 1));
  } catch (const YAML::Exception& e) {
    throw ConfigError(where + ": value is not valid YAML: " + e.msg);
  }
  step->params[param] = ParseParamNode(*decl, value, Context{where, "", false});
}

void CheckContracts(const PipelineConfig& config, const Registry& registry) {
  std::set<View> views;
  for (auto v : SourceViews(config.source.type)) views.insert(v);
  const std::string source_name = std::string(EnumName(config.source.type));
  std::set<std::string> types;
  for (std::size_t i = 0; i < config.steps.size(); ++i) {
    const auto& step = config.steps[i];
    const auto& description = registry.GetAnnotator(step.annotator).description;
    const auto& contract = description.contract;
    const std::string prefix = step.location.ToString() + ": steps[" + std::to_string(i) + "] ('" +
                               step.name + "', " + step.annotator + ")";
    if (step.async) {
      // What the memory stores of a frame: its views but the derived ones
      // it was not asked to keep, and every live step's annotations.
      std::set<View> stored = views;
      if (!config.memory_store_normals) stored.erase(View::kNormals);
      if (!config.memory_store_labels) stored.erase(View::kLabels);
      for (auto view : contract.reads_views) {
        if (!stored.count(view)) {
          throw ConfigError(prefix + " is asynchronous and reads the view '" + std::string(EnumName(view)) +
                            "', which the memory does not store" +
                            (view == View::kNormals || view == View::kLabels
                                 ? " (keep it with memory: {store: [" + std::string(EnumName(view)) + "]})"
                                 : std::string(" (no earlier step provides it)")));
        }
      }
      for (const auto& type : contract.reads_types) {
        if (!types.count(type) && config.source.type != SourceKind::kMemory) {
          throw ConfigError(prefix + " is asynchronous and reads '" + type +
                            "', which no earlier step of the frame loop writes");
        }
      }
      // Its writes come later, from a worker: no step of the loop sees them.
      continue;
    }
    auto writers_of = [&](auto matches) {
      std::vector<std::string> names;
      for (const auto* d : registry.annotators()) {
        if (matches(d->contract)) names.push_back(d->name);
      }
      return names.empty() ? std::string() : " (written by: " + Joined(names) + ")";
    };
    for (auto view : contract.reads_views) {
      if (!views.count(view)) {
        throw ConfigError(prefix + " reads the view '" + std::string(EnumName(view)) +
                          "', which neither the " +
                          (config.source.type == SourceKind::kAuto
                               ? std::string("source (its type follows the input; pin source.type for rgbd views)")
                               : source_name + " source") +
                          " nor an earlier step provides" + writers_of([&](const Contract& c) {
                            return std::count(c.writes_views.begin(), c.writes_views.end(), view) > 0;
                          }));
      }
    }
    for (const auto& type : contract.reads_types) {
      if (!registry.FindType(type)) {
        throw ConfigError(prefix + " reads type '" + type + "', which no loaded plugin registers (" +
                          description.origin + ")");
      }
      // A memory source replays stored annotations: any registered type may be there.
      if (!types.count(type) && config.source.type != SourceKind::kMemory) {
        throw ConfigError(prefix + " reads '" + type + "', which no earlier step writes" +
                          writers_of([&](const Contract& c) {
                            return std::count(c.writes_types.begin(), c.writes_types.end(), type) > 0;
                          }));
      }
    }
    for (const auto& type : contract.optional_types) {
      if (!registry.FindType(type)) {
        throw ConfigError(prefix + " reads type '" + type + "', which no loaded plugin registers (" +
                          description.origin + ")");
      }
    }
    for (const auto& type : contract.writes_types) {
      if (!registry.FindType(type)) {
        throw ConfigError(prefix + " writes type '" + type + "', which no loaded plugin registers (" +
                          description.origin + ")");
      }
      types.insert(type);
    }
    for (auto view : contract.writes_views) views.insert(view);
  }
}

// Counts a text's documents by yaml-cpp's parser events, without building
// nodes. Every event but a collection's or document's end consumes input,
// so more events than a small multiple of the text's length means the
// parser is going round in circles: yaml-cpp 0.7's LoadAll does so on some
// malformed texts (found by fuzz/pipeline_fuzz.cc), building nodes until
// memory runs out.
class DocumentCounter final : public YAML::EventHandler {
 public:
  DocumentCounter(std::size_t max_events, std::string display_name)
      : max_events_(max_events), display_name_(std::move(display_name)) {}
  std::size_t documents() const noexcept { return documents_; }

  // Thrown at once: the parser's trouble may lie in what follows.
  void OnDocumentStart(const YAML::Mark& mark) override {
    if (++documents_ == 2) {
      throw ConfigError(display_name_ + ":" + std::to_string(mark.line + 1) +
                        ": a second YAML document starts here; a descriptor is one document (remove the '---', or "
                        "check the indentation of the lines before)");
    }
    Count(mark);
  }
  void OnDocumentEnd() override { Count(YAML::Mark::null_mark()); }
  void OnNull(const YAML::Mark& mark, YAML::anchor_t) override { Count(mark); }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t) override { Count(mark); }
  void OnScalar(const YAML::Mark& mark, const std::string&, YAML::anchor_t, const std::string&) override {
    Count(mark);
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {
    Count(mark);
  }
  void OnSequenceEnd() override { Count(YAML::Mark::null_mark()); }
  void OnMapStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {
    Count(mark);
  }
  void OnMapEnd() override { Count(YAML::Mark::null_mark()); }

 private:
  void Count(const YAML::Mark& mark) {
    if (!mark.is_null()) last_ = mark;
    if (++events_ > max_events_) {
      throw ConfigError(display_name_ + ":" + std::to_string(last_.line + 1) +
                        ": the YAML parser cannot make sense of the text after this line (check its indentation)");
    }
  }
  std::size_t max_events_;
  std::string display_name_;
  std::size_t events_ = 0, documents_ = 0;
  YAML::Mark last_ = YAML::Mark::null_mark();
};

YAML::Node LoadYaml(std::string_view text, const std::string& display_name) {
  const std::string copy(text);
  try {
    // A second document ("---") would otherwise be ignored without a word.
    std::istringstream in(copy);
    YAML::Parser parser(in);
    DocumentCounter counter(4 * copy.size() + 64, display_name);
    while (parser.HandleNextDocument(counter)) {
    }
    return counter.documents() == 0 ? YAML::Node() : YAML::Load(copy);
  } catch (const YAML::ParserException& e) {
    throw ConfigError(display_name + ":" + std::to_string(e.mark.line + 1) + ":" +
                      std::to_string(e.mark.column + 1) + ": YAML syntax error: " + e.msg);
  }
}

// `memory: URI`, or `memory: {uri: URI, store: [normals, labels]}`.
void ParseMemory(const YAML::Node& node, const Context& ctx, PipelineConfig& config) {
  if (node.IsMap()) {
    CheckKeys(node, ctx, {"uri", "store"});
    if (!node["uri"]) ctx.Fail(node, "missing key 'uri' (e.g. sqlite:memory.db)");
    config.memory = ScalarString(node["uri"], ctx.Child("uri"));
    if (const auto store = node["store"]) {
      const Context store_ctx = ctx.Child("store");
      if (!store.IsSequence()) store_ctx.Fail(store, "expected a list of derived views (normals, labels), got " + Quote(store));
      for (const auto& item : store) {
        const std::string view = ScalarString(item, store_ctx);
        if (view == "normals") {
          config.memory_store_normals = true;
        } else if (view == "labels") {
          config.memory_store_labels = true;
        } else {
          store_ctx.Fail(item, "'" + view + "' is not a derived view (normals, labels); the sensor's views are always stored");
        }
      }
    }
  } else {
    config.memory = ScalarString(node, ctx);
  }
  if (config.memory.empty()) ctx.Fail(node, "empty (expected sqlite:PATH or mongodb://HOST:PORT/DB)");
  // What `percas run` would refuse, `percas validate` refuses too.
  if (const std::string scheme = UnknownMemoryScheme(config.memory); !scheme.empty()) {
    ctx.Fail(node.IsMap() ? node["uri"] : node, "'" + RedactUri(config.memory) + "' has the unknown scheme '" +
                                                    scheme +
                                                    "' (expected sqlite:PATH, a file path or mongodb://HOST:PORT/DB)");
  }
}

const AnnotatorFactory& StepFactory(const YAML::Node& node, const Context& step_ctx, const Registry& registry,
                                    const std::string& annotator) {
  if (const AnnotatorFactory* factory = registry.FindAnnotator(annotator)) return *factory;
  try {
    return registry.GetAnnotator(annotator);
  } catch (const Error& e) {
    step_ctx.Child("annotator").Fail(node["annotator"], e.what());
  }
}

void ParseSource(const YAML::Node& source, const Context& source_ctx, PipelineConfig& config) {
  CheckKeys(source, source_ctx, {"type", "path", "on_error"});
  config.source = SourceConfig{};
  config.source.location = source_ctx.Where(source);
  if (source["type"]) {
    const std::string type = ScalarString(source["type"], source_ctx.Child("type"));
    const auto& names = PercasEnumNames(SourceKind{});
    const auto found = std::find(names.begin() + 1, names.end(), type);  // "auto" is leaving it out
    if (found == names.end()) {
      source_ctx.Child("type").Fail(source["type"], "'" + type + "' is not a frame source (pcd, rgbd, memory)");
    }
    config.source.type = static_cast<SourceKind>(found - names.begin());
  }
  if (source["path"]) config.source.path = ScalarString(source["path"], source_ctx.Child("path"));
  if (source["on_error"]) {
    const auto policy = ScalarString(source["on_error"], source_ctx.Child("on_error"));
    if (policy != "skip" && policy != "stop") {
      source_ctx.Child("on_error").Fail(source["on_error"], "'" + policy + "' is not one of skip, stop");
    }
    config.source.stop_on_error = policy == "stop";
  }
}

// A step of a descriptor without `extends`: the whole step.
// async, trigger and priority of a step (new, or edited by `extends`).
void ParseAsync(const YAML::Node& node, const Context& step_ctx, StepConfig& step) {
  if (node["async"]) step.async = ParseBool(node["async"], step_ctx.Child("async"));
  if (node["trigger"]) {
    const auto trigger = ScalarString(node["trigger"], step_ctx.Child("trigger"));
    const auto& names = PercasEnumNames(AsyncTrigger{});
    const auto it = std::find(names.begin(), names.end(), trigger);
    if (it == names.end()) {
      step_ctx.Child("trigger").Fail(node["trigger"], "'" + trigger + "' is not one of every_scene, new_object, changed_object");
    }
    step.trigger = static_cast<AsyncTrigger>(it - names.begin());
  }
  if (node["priority"]) {
    try {
      step.priority = node["priority"].as<int>();
    } catch (const YAML::Exception&) {
      step_ctx.Child("priority").Fail(node["priority"], "expected an integer");
    }
  }
  for (const char* key : {"trigger", "priority"}) {
    if (node[key] && !step.async) step_ctx.Child(key).Fail(node[key], "only an asynchronous step (async: true) has one");
  }
}

StepConfig ParseStep(const YAML::Node& node, const Context& step_ctx, const Registry& registry) {
  CheckKeys(node, step_ctx, {"annotator", "name", "params", "on_error", "async", "trigger", "priority"});
  if (!node["annotator"]) step_ctx.Fail(node, "missing key 'annotator'");
  StepConfig step;
  step.location = step_ctx.Where(node);
  step.annotator = ScalarString(node["annotator"], step_ctx.Child("annotator"));
  const AnnotatorFactory& factory = StepFactory(node, step_ctx, registry, step.annotator);
  step.name = node["name"] ? ScalarString(node["name"], step_ctx.Child("name")) : step.annotator;
  if (node["on_error"]) step.on_error = ParseOnError(node["on_error"], step_ctx.Child("on_error"));
  step.params = ParseParamMap(factory.description, node["params"], step_ctx.Child("params"));
  ParseAsync(node, step_ctx, step);
  return step;
}

std::vector<StepConfig>::iterator FindStep(std::vector<StepConfig>& steps, const std::string& name) {
  return std::find_if(steps.begin(), steps.end(), [&](const StepConfig& s) { return s.name == name; });
}

std::string StepNames(const std::vector<StepConfig>& steps) {
  std::vector<std::string> names;
  for (const auto& s : steps) names.push_back(s.name);
  return Joined(names);
}

// A step of a descriptor that extends another: it changes the step of the
// same name (params merged key by key, on_error replaced, or `remove: true`),
// or adds a new one at the end, `after:` or `before:` a named step.
void ApplyStepEdit(const YAML::Node& node, const Context& step_ctx, const Registry& registry,
                   std::vector<StepConfig>& steps) {
  CheckKeys(node, step_ctx,
            {"annotator", "name", "params", "on_error", "remove", "after", "before", "async", "trigger", "priority"});
  const std::string name = node["name"] ? ScalarString(node["name"], step_ctx.Child("name"))
                           : node["annotator"] ? ScalarString(node["annotator"], step_ctx.Child("annotator"))
                                               : std::string();
  if (name.empty()) step_ctx.Fail(node, "missing key 'name' (the step to change) or 'annotator' (a step to add)");
  auto existing = FindStep(steps, name);
  if (existing != steps.end()) {
    if (node["after"] || node["before"]) {
      step_ctx.Fail(node, "step '" + name + "' is already in the base pipeline; 'after'/'before' place new steps");
    }
    if (node["annotator"]) {
      const auto annotator = ScalarString(node["annotator"], step_ctx.Child("annotator"));
      if (annotator != existing->annotator) {
        step_ctx.Child("annotator").Fail(node["annotator"], "step '" + name + "' of the base pipeline runs " +
                                                                existing->annotator + ", not " + annotator +
                                                                " (give the new step another name)");
      }
    }
    if (node["remove"]) {
      if (!ParseBool(node["remove"], step_ctx.Child("remove"))) return;
      if (node["params"] || node["on_error"] || node["async"] || node["trigger"] || node["priority"]) {
        step_ctx.Fail(node, "a removed step takes no params, on_error, async, trigger or priority");
      }
      steps.erase(existing);
      return;
    }
    const auto& factory = registry.GetAnnotator(existing->annotator);
    for (auto& [key, value] : ParseParamMap(factory.description, node["params"], step_ctx.Child("params"))) {
      existing->params[key] = std::move(value);
    }
    if (node["on_error"]) existing->on_error = ParseOnError(node["on_error"], step_ctx.Child("on_error"));
    ParseAsync(node, step_ctx, *existing);
    return;
  }
  if (node["remove"]) {
    step_ctx.Child("remove").Fail(node["remove"], "the base pipeline has no step '" + name + "' (its steps: " +
                                                      StepNames(steps) + ")");
  }
  if (!node["annotator"]) {
    step_ctx.Fail(node, "the base pipeline has no step '" + name + "' (its steps: " + StepNames(steps) +
                            "); a new step needs 'annotator'");
  }
  YAML::Node plain;
  for (const char* key : {"annotator", "name", "params", "on_error", "async", "trigger", "priority"}) {
    if (node[key]) plain[key] = node[key];
  }
  StepConfig step = ParseStep(plain, step_ctx, registry);
  step.location = step_ctx.Where(node);
  auto at = steps.end();
  for (const char* where : {"after", "before"}) {
    if (!node[where]) continue;
    if (node["after"] && node["before"]) step_ctx.Fail(node, "give 'after' or 'before', not both");
    const auto anchor = ScalarString(node[where], step_ctx.Child(where));
    at = FindStep(steps, anchor);
    if (at == steps.end()) {
      step_ctx.Child(where).Fail(node[where], "the base pipeline has no step '" + anchor + "' (its steps: " +
                                                  StepNames(steps) + ")");
    }
    if (std::string(where) == "after") ++at;
  }
  steps.insert(at, std::move(step));
}

YAML::Node LoadYaml(std::string_view text, const std::string& display_name);
PipelineConfig ParseDescriptorText(std::string_view text, const std::string& display_name, const Registry& registry,
                                   std::vector<std::string>& chain);

PipelineConfig ParseRoot(const YAML::Node& root, const std::string& file, const Registry& registry,
                         std::vector<std::string>& chain) {
  const Context ctx{file, "", true};
  if (!root.IsDefined() || root.IsNull()) throw ConfigError(file + ": the file is empty");
  CheckKeys(root, ctx, {"name", "description", "source", "steps", "memory", "extends"});

  PipelineConfig config;
  const bool extends = static_cast<bool>(root["extends"]);
  if (extends) {
    const auto extends_ctx = ctx.Child("extends");
    const auto base_name = ScalarString(root["extends"], extends_ctx);
    const std::string base = ResolvePipeline(
        base_name, std::filesystem::path(file).parent_path().string());
    if (base.empty()) {
      extends_ctx.Fail(root["extends"], "no pipeline '" + base_name + "' beside this file or among the shipped "
                                        "pipelines (" + ShippedPipelineDir() + ")");
    }
    std::error_code ec;
    const std::string canonical = std::filesystem::weakly_canonical(base, ec).string();
    if (std::find(chain.begin(), chain.end(), canonical) != chain.end()) {
      extends_ctx.Fail(root["extends"], "'" + base_name + "' extends this file again (a cycle)");
    }
    chain.push_back(canonical);
    std::ifstream in(base);
    if (!in) extends_ctx.Fail(root["extends"], base + ": cannot open the pipeline descriptor");
    std::stringstream text;
    text << in.rdbuf();
    config = ParseDescriptorText(text.str(), base, registry, chain);
    chain.pop_back();
  }
  config.file = file;
  config.name = root["name"] ? ScalarString(root["name"], ctx.Child("name"))
                             : std::filesystem::path(file).stem().string();
  if (root["description"]) {
    config.description = ScalarString(root["description"], ctx.Child("description"));
  }
  if (root["memory"]) ParseMemory(root["memory"], ctx.Child("memory"), config);
  // Without a source (or its type) the input decides: a directory of rgb/
  // and depth/ is an rgbd source, PCD files a pcd source (DetectSourceKind).
  if (root["source"]) ParseSource(root["source"], ctx.Child("source"), config);

  const auto steps = root["steps"];
  const auto steps_ctx = ctx.Child("steps");
  if (!steps && !extends) ctx.Fail(root, "missing key 'steps' (a list of annotator steps)");
  if (steps && (!steps.IsSequence() || (steps.size() == 0 && !extends))) {
    steps_ctx.Fail(steps, "expected a non-empty list of steps, got " + Quote(steps));
  }
  for (std::size_t i = 0; steps && i < steps.size(); ++i) {
    if (extends) {
      ApplyStepEdit(steps[i], steps_ctx.Index(i), registry, config.steps);
      continue;
    }
    StepConfig step = ParseStep(steps[i], steps_ctx.Index(i), registry);
    if (FindStep(config.steps, step.name) != config.steps.end()) {
      const auto node = steps[i];
      steps_ctx.Index(i).Child("name").Fail(node["name"] ? node["name"] : node,
                                            "step name '" + step.name +
                                                "' is used twice; give one step a distinct 'name'");
    }
    config.steps.push_back(std::move(step));
  }
  if (config.steps.empty()) ctx.Fail(root, "the pipeline has no steps left");
  return config;
}

// One descriptor's text, its extends resolved, with every error naming
// `display_name` (yaml-cpp's conversion failures, e.g. a non-scalar key,
// included). `chain` holds the files being parsed, against cycles.
PipelineConfig ParseDescriptorText(std::string_view text, const std::string& display_name, const Registry& registry,
                                   std::vector<std::string>& chain) {
  const YAML::Node root = LoadYaml(text, display_name);
  try {
    return ParseRoot(root, display_name, registry, chain);
  } catch (const YAML::Exception& e) {
    throw ConfigError(display_name + ":" + std::to_string(e.mark.line + 1) + ":" +
                      std::to_string(e.mark.column + 1) + ": " + e.msg);
  }
}

}  // namespace

std::string SourceLocation::ToString() const {
  std::string out = file;
  if (line > 0) out += ":" + std::to_string(line) + ":" + std::to_string(column);
  return out;
}

std::vector<View> SourceViews(SourceKind source_type) {
  // A source that follows the input gives what every frame source gives.
  if (source_type == SourceKind::kPcd || source_type == SourceKind::kAuto) return {View::kCloud, View::kColor};
  if (source_type == SourceKind::kRgbd) return {View::kColor, View::kDepth, View::kIntrinsics, View::kCloud};
  // Stored scenes hold the sensor's views and the hypotheses; normals and
  // labels only when the storing run asked for them, so a replay that reads
  // them must rebuild them.
  if (source_type == SourceKind::kMemory) {
    return {View::kColor, View::kDepth, View::kCloud, View::kIntrinsics, View::kHypotheses};
  }
  return {};
}

std::string ShippedPipelineDir() {
  std::error_code ec;
  if (const char* env = std::getenv("PERCAS_PIPELINE_DIR"); env && *env) return env;
  const std::string lib = LibraryDirectory();
  // <prefix>/lib or <prefix>/lib/<multiarch>: share/ is beside lib/.
  for (auto dir = std::filesystem::path(lib); !lib.empty() && dir.has_relative_path(); dir = dir.parent_path()) {
    const auto installed = dir.parent_path() / "share" / "percas" / "pipelines";
    if (std::filesystem::is_directory(installed, ec)) return installed.string();
    if (dir.filename() == "lib") break;
  }
#ifdef PERCAS_SOURCE_PIPELINE_DIR
  if (std::filesystem::is_directory(PERCAS_SOURCE_PIPELINE_DIR, ec)) return PERCAS_SOURCE_PIPELINE_DIR;
#endif
  return {};
}

std::string ResolvePipeline(const std::string& name_or_path, const std::string& base_dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path given(name_or_path);
  if (!base_dir.empty() && given.is_relative() && fs::is_regular_file(fs::path(base_dir) / given, ec)) {
    return (fs::path(base_dir) / given).string();
  }
  if (fs::is_regular_file(given, ec)) return name_or_path;
  // A shipped descriptor by name: a bare name, with or without .yaml.
  if (given.has_parent_path()) return {};
  const std::string dir = ShippedPipelineDir();
  if (dir.empty()) return {};
  for (const std::string& file : {name_or_path, name_or_path + ".yaml"}) {
    if (fs::is_regular_file(fs::path(dir) / file, ec)) return (fs::path(dir) / file).string();
  }
  return {};
}

PipelineConfig ParsePipeline(std::string_view yaml_text, const std::string& display_name,
                             const Registry& registry, const std::vector<std::string>& overrides) {
  std::vector<std::string> chain;
  std::error_code ec;
  chain.push_back(std::filesystem::weakly_canonical(display_name, ec).string());
  PipelineConfig config = ParseDescriptorText(yaml_text, display_name, registry, chain);
  for (const auto& o : overrides) ApplyOverride(config, registry, o);
  try {
    CheckContracts(config, registry);
  } catch (const ConfigError& e) {
    // A step of the base that this file's edits broke (a removed producer):
    // the base's line is where, this file is why.
    const std::string message = e.what();
    if (message.rfind(display_name + ":", 0) == 0 || message.rfind("--set", 0) == 0) throw;
    throw ConfigError(display_name + ": with its changes to the pipeline it extends: " + message);
  }
  return config;
}

PipelineConfig LoadPipeline(const std::string& path_or_name, const Registry& registry,
                            const std::vector<std::string>& overrides) {
  const std::string resolved = ResolvePipeline(path_or_name);
  const std::string& path = resolved.empty() ? path_or_name : resolved;
  std::ifstream in(path);
  if (!in) {
    const std::string dir = ShippedPipelineDir();
    throw ConfigError(path + ": cannot open the pipeline descriptor" +
                      (dir.empty() ? std::string() : " (nor is it a shipped pipeline in " + dir + ")"));
  }
  std::stringstream text;
  text << in.rdbuf();
  return ParsePipeline(text.str(), path, registry, overrides);
}

ParamValues ParseParams(const AnnotatorDescription& annotator, std::string_view yaml_text,
                        const std::string& context) {
  return ParseParamMap(annotator, LoadYaml(yaml_text, context), Context{context, "", true});
}

}  // namespace percas
