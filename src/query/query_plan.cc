#include "percas/query/query_plan.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <tuple>

#include "percas/error.h"
#include "percas/pipeline/pipeline_loader.h"
#include "percas/registry.h"
#include "percas/typesystem/object_identity.h"

namespace percas {
namespace {

// What a step may need: an annotation type or a view.
struct Output {
  std::string type;            // empty for a view
  View view = View::kCloud;
  std::string Name() const { return type.empty() ? "the " + std::string(EnumName(view)) + " view" : type; }
};

class Planner {
 public:
  Planner(const Registry& registry, const PlanInputs& provided, const AnnotatorCosts& costs)
      : registry_(registry), costs_(costs) {
    provided_.insert(provided.views.begin(), provided.views.end());
    provided_types_.insert(provided.types.begin(), provided.types.end());
    for (const auto& [name, ms] : costs_) unmeasured_ms_ += ms / static_cast<double>(costs_.size());
  }

  // Adds `annotator` and what it needs to `chosen`, producers first.
  void Add(const std::string& annotator, const std::string& reason, std::vector<QueryPlan::Step>& chosen) const {
    std::vector<std::string> stack;
    Resolve(annotator, reason, chosen, stack);
  }

 private:
  static bool Has(const std::vector<QueryPlan::Step>& chosen, const std::string& name) {
    return std::any_of(chosen.begin(), chosen.end(), [&](const auto& s) { return s.annotator == name; });
  }

  void Resolve(const std::string& annotator, const std::string& reason, std::vector<QueryPlan::Step>& chosen,
               std::vector<std::string>& stack) const {
    if (Has(chosen, annotator)) return;
    if (std::find(stack.begin(), stack.end(), annotator) != stack.end()) {
      std::string cycle;
      for (const auto& s : stack) cycle += s + " needs ";
      throw ConfigError("the annotators' contracts form a cycle: " + cycle + annotator);
    }
    stack.push_back(annotator);
    const Contract& contract = registry_.GetAnnotator(annotator).description.contract;
    std::vector<Output> needs;
    for (View v : contract.reads_views) {
      if (!provided_.count(v)) needs.push_back({"", v});
    }
    for (const auto& t : contract.reads_types) {
      if (!provided_types_.count(t)) needs.push_back({t, View::kCloud});
    }
    for (const Output& need : needs) {
      if (Satisfied(need, chosen)) continue;
      const std::string producer = ChooseProducer(need, annotator, chosen, stack);
      Resolve(producer, need.Name() + " for " + annotator, chosen, stack);
    }
    stack.pop_back();
    chosen.push_back({annotator, reason});
  }

  // Whether `views` or `types` (a contract's reads or writes) name `o`.
  static bool Names(const std::vector<View>& views, const std::vector<std::string>& types, const Output& o) {
    return o.type.empty() ? std::find(views.begin(), views.end(), o.view) != views.end()
                          : std::find(types.begin(), types.end(), o.type) != types.end();
  }

  bool Writes(const std::string& annotator, const Output& o) const {
    const Contract& c = registry_.GetAnnotator(annotator).description.contract;
    return Names(c.writes_views, c.writes_types, o);
  }

  bool Satisfied(const Output& o, const std::vector<QueryPlan::Step>& chosen) const {
    return std::any_of(chosen.begin(), chosen.end(), [&](const auto& s) { return Writes(s.annotator, o); });
  }

  // What the steps `trial` adds after `chosen` cost: their measured time,
  // 0 without measurements (the step count then decides).
  double Cost(const std::vector<QueryPlan::Step>& trial, std::size_t chosen) const {
    double ms = 0;
    for (std::size_t k = chosen; k < trial.size(); ++k) {
      const auto it = costs_.find(trial[k].annotator);
      ms += it != costs_.end() ? it->second : unmeasured_ms_;
    }
    return ms;
  }

  // The writer of `need` whose added steps cost least (Cost), then add the
  // fewest steps, then the first by name; a writer that itself reads
  // `need` does not count.
  std::string ChooseProducer(const Output& need, const std::string& reader, const std::vector<QueryPlan::Step>& chosen,
                             const std::vector<std::string>& stack) const {
    std::optional<std::tuple<double, std::size_t, std::string>> best;
    std::string last_error;
    for (const AnnotatorDescription* d : registry_.annotators()) {
      if (d->name == reader || !Writes(d->name, need)) continue;
      if (Names(d->contract.reads_views, d->contract.reads_types, need)) continue;
      std::vector<QueryPlan::Step> trial = chosen;
      std::vector<std::string> trial_stack = stack;
      try {
        Resolve(d->name, "", trial, trial_stack);
      } catch (const ConfigError& e) {
        last_error = e.what();
        continue;
      }
      const auto candidate = std::make_tuple(Cost(trial, chosen.size()), trial.size() - chosen.size(), d->name);
      if (!best || candidate < *best) best = candidate;
    }
    if (!best) {
      throw ConfigError(last_error.empty() ? "no annotator outputs " + need.Name() + ", which " + reader + " reads"
                                           : last_error);
    }
    return std::get<2>(*best);
  }

  const Registry& registry_;
  const AnnotatorCosts& costs_;
  double unmeasured_ms_ = 0;  // the measured steps' mean
  std::set<View> provided_;
  std::set<std::string> provided_types_;
};

}  // namespace

AnnotatorCosts LoadAnnotatorCosts(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot read the step costs");
  std::stringstream text;
  text << in.rdbuf();
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(text.str());
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError(path + ": not JSON: " + e.what());
  }
  if (!doc.is_object() || !doc.contains("annotators") || !doc["annotators"].is_object()) {
    throw ConfigError(path + ": expected {\"annotators\": {NAME: {\"mean_ms\": ms}, ...}} (percas run --profile)");
  }
  AnnotatorCosts costs;
  for (const auto& [name, entry] : doc["annotators"].items()) {
    if (!entry.is_object() || !entry.contains("mean_ms") || !entry["mean_ms"].is_number() ||
        !std::isfinite(entry["mean_ms"].get<double>()) || entry["mean_ms"].get<double>() < 0) {
      throw ConfigError(path + ": annotators." + name + ".mean_ms: expected a number of milliseconds, at least 0");
    }
    costs[name] = entry["mean_ms"].get<double>();
  }
  return costs;
}

QueryPlan PlanQuery(const Query& query, const AttributeCatalogue& catalogue, const Registry& registry,
                    SourceKind source, const AnnotatorCosts& costs) {
  query.Validated(catalogue);
  const Planner planner(registry, PlanInputs{SourceViews(source), {}}, costs);
  QueryPlan plan;
  for (const auto& c : query.detect().where) {
    const auto* entry = catalogue.Find(c.key);
    planner.Add(entry->annotator, c.key + " (asked)", plan.steps);
  }
  // The memory's objects come from the step that resolves identities: last,
  // after every annotation it records.
  const AnnotatorDescription* identity = nullptr;
  for (const AnnotatorDescription* d : registry.annotators()) {
    const auto& w = d->contract.writes_types;
    if (!identity && std::find(w.begin(), w.end(), ObjectIdentity::kTypeName) != w.end()) identity = d;
  }
  if (!identity) throw ConfigError("no annotator outputs percas.ObjectIdentity, which remembering objects needs");
  planner.Add(identity->name, "remembered objects (percas.ObjectIdentity)", plan.steps);
  return plan;
}

QueryPlan PlanAttributes(const std::vector<std::string>& keys, const AttributeCatalogue& catalogue,
                         const Registry& registry, const PlanInputs& provided, const AnnotatorCosts& costs) {
  const Planner planner(registry, provided, costs);
  QueryPlan plan;
  for (const auto& key : keys) {
    const auto* entry = catalogue.Find(key);
    if (!entry) throw ConfigError("unknown attribute '" + key + "' (known: " + catalogue.KeyList() + ")");
    planner.Add(entry->annotator, key + " (asked)", plan.steps);
  }
  return plan;
}

std::string PlanDescriptor(const QueryPlan& plan, const std::string& query_text, SourceKind source) {
  std::string one_line = query_text;
  std::replace(one_line.begin(), one_line.end(), '\n', ' ');
  std::string out = "# Planned by `percas plan` for " + one_line + "\n";
  out += "# Every parameter at its default; `percas describe ANNOTATOR` lists them.\n";
  out += "name: planned\n";
  // Auto: the input decides (pcd files or an rgbd directory).
  if (source != SourceKind::kAuto) out += "source:\n  type: " + std::string(EnumName(source)) + "\n";
  out += "steps:\n";
  for (const auto& s : plan.steps) out += "  - annotator: " + s.annotator + "  # " + s.reason + "\n";
  return out;
}

}  // namespace percas
