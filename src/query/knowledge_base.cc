#include "percas/query/knowledge_base.h"

#include <SWI-Prolog.h>

#include <cmath>
#include <fstream>
#include <mutex>
#include <sstream>
#include <unordered_set>

#include "percas/error.h"
#include "percas/memory/perceptual_memory.h"
#include "percas/query/attribute_catalogue.h"
#include "percas/query/spatial_relation.h"
#include "percas/world/semantic_map.h"
#include "query/knowledge_base_prelude.h"

namespace percas {
namespace {

// SWI-Prolog has one runtime per process; every call into it holds this.
std::mutex &EngineMutex() {
  static std::mutex mutex;
  return mutex;
}

// A term-building step failed: only on a Prolog stack overflow.
void Check(int ok, const char *what) {
  if (!ok)
    throw Error(std::string("Prolog: out of stack space while ") + what);
}

// Starts the runtime once and gives the calling thread an engine. Prolog's
// signal handling stays off: the process is the robot's, not Prolog's.
void EnsureEngine() {
  if (!PL_is_initialised(nullptr, nullptr)) {
    static char a0[] = "percas", a1[] = "-q", a2[] = "--no-signals",
                a3[] = "--no-packs", a4[] = "--no-tty",
                a5[] = "--stack-limit=256m", a6[] = "-f", a7[] = "none",
                a8[] = "--no-debug";
    static char *argv[] = {a0, a1, a2, a3, a4, a5, a6, a7, a8, nullptr};
    if (!PL_initialise(9, argv)) {
      throw ConfigError("Prolog: SWI-Prolog did not start (is swi-prolog-core "
                        "installed with its boot file?)");
    }
    // The library's predicates, from the text compiled into percas.
    const fid_t frame = PL_open_foreign_frame();
    const term_t load = PL_new_term_ref();
    Check(PL_chars_to_term(
              "[Text, setup_call_cleanup(open_string(Text, S),"
              " load_files(percas_kb, [stream(S), silent(true)]), close(S))]",
              load),
          "loading the prelude");
    const term_t text = PL_new_term_ref(), goal = PL_new_term_ref(),
                 rest = PL_new_term_ref();
    Check(PL_get_list(load, text, rest) && PL_get_list(rest, goal, rest),
          "loading the prelude");
    Check(PL_unify_chars(text, PL_STRING | REP_UTF8, static_cast<size_t>(-1),
                         prolog::kPrelude),
          "loading the prelude");
    bool loaded = PL_call(goal, nullptr);
    if (loaded) {
      const term_t args = PL_new_term_refs(3);
      loaded = PL_put_float(args, spatial::kNextToDistance) && PL_put_float(args + 1, spatial::kSupportGap) &&
               PL_put_float(args + 2, spatial::kBesideMargin) &&
               PL_call_predicate(nullptr, PL_Q_NODEBUG | PL_Q_CATCH_EXCEPTION,
                                 PL_predicate("percas_kb_geometry", 3, "percas_kb"), args);
    }
    PL_discard_foreign_frame(frame);
    if (!loaded)
      throw Error(
          "Prolog: the knowledge-base prelude did not load (a percas bug)");
  }
  if (PL_thread_self() == -1 && PL_thread_attach_engine(nullptr) < 0) {
    throw Error("Prolog: no engine for this thread");
  }
}

// Frees the term references a call made, whatever it throws.
class Frame {
public:
  Frame() : id_(PL_open_foreign_frame()) {}
  ~Frame() { PL_discard_foreign_frame(id_); }
  Frame(const Frame &) = delete;
  Frame &operator=(const Frame &) = delete;

private:
  fid_t id_;
};

term_t Atom(const std::string &s) {
  const term_t t = PL_new_term_ref();
  Check(PL_put_chars(t, PL_ATOM | REP_UTF8, s.size(), s.data()),
        "building an atom");
  return t;
}

term_t String(const std::string &s) {
  const term_t t = PL_new_term_ref();
  Check(PL_put_chars(t, PL_STRING | REP_UTF8, s.size(), s.data()),
        "building a string");
  return t;
}

term_t Int(std::int64_t v) {
  const term_t t = PL_new_term_ref();
  Check(PL_put_int64(t, v), "building an integer");
  return t;
}

term_t Float(double v) {
  const term_t t = PL_new_term_ref();
  Check(PL_put_float(t, v), "building a float");
  return t;
}

term_t Compound(const char *name, std::initializer_list<term_t> args) {
  const term_t t = PL_new_term_ref();
  const term_t a0 = PL_new_term_refs(static_cast<int>(args.size()));
  int k = 0;
  for (const term_t a : args)
    Check(PL_put_term(a0 + k++, a), "building a term");
  const atom_t functor_name = PL_new_atom(name);
  const functor_t functor = PL_new_functor(functor_name, args.size());
  PL_unregister_atom(functor_name); // the functor holds it
  Check(PL_cons_functor_v(t, functor, a0), "building a term");
  return t;
}

term_t List(const std::vector<term_t> &items) {
  const term_t list = PL_new_term_ref();
  PL_put_nil(list);
  for (auto it = items.rbegin(); it != items.rend(); ++it)
    Check(PL_cons_list(list, *it, list), "building a list");
  return list;
}

std::string Text(term_t t) {
  char *s = nullptr;
  size_t n = 0;
  if (!PL_get_nchars(t, &n, &s, CVT_ATOMIC | CVT_WRITE | BUF_STACK | REP_UTF8))
    return "?";
  return std::string(s, n);
}

// Calls percas_kb:Name(Args...) once; false when it fails.
bool Call(const char *name, std::initializer_list<term_t> args) {
  const predicate_t p =
      PL_predicate(name, static_cast<int>(args.size()), "percas_kb");
  const term_t a0 = PL_new_term_refs(static_cast<int>(args.size()));
  int k = 0;
  for (const term_t a : args)
    Check(PL_put_term(a0 + k++, a), "calling Prolog");
  return PL_call_predicate(nullptr, PL_Q_NODEBUG | PL_Q_CATCH_EXCEPTION, p, a0);
}

// An entry point's error argument: empty when it succeeded.
void ThrowIfError(term_t error, const std::string &context) {
  const std::string message = Text(error);
  if (!message.empty())
    throw ConfigError(context + message);
}

} // namespace

struct KnowledgeBase::State {
  std::string module;
  std::unordered_set<std::string> ids;
  std::vector<std::string> keys;
};

bool KnowledgeBase::Available() noexcept { return true; }

KnowledgeBase::KnowledgeBase(const AttributeCatalogue &catalogue)
    : state_(std::make_unique<State>()) {
  static int next = 0;
  std::lock_guard lock(EngineMutex());
  EnsureEngine();
  state_->module = "percas_kb_" + std::to_string(++next);
  Frame frame;
  std::vector<term_t> keys, domains;
  for (const auto &e : catalogue.entries()) {
    keys.push_back(Atom(e.key));
    state_->keys.push_back(e.key);
    if (e.values.empty())
      continue;
    std::vector<term_t> values;
    for (const auto &v : e.values)
      values.push_back(Atom(v));
    domains.push_back(Compound("-", {Atom(e.key), List(values)}));
  }
  if (!Call("percas_kb_init",
            {Atom(state_->module), List(keys), List(domains)})) {
    throw Error("Prolog: knowledge base " + state_->module +
                " did not initialise (a percas bug)");
  }
}

KnowledgeBase::~KnowledgeBase() = default;

std::size_t KnowledgeBase::size() const noexcept { return state_->ids.size(); }

void KnowledgeBase::Assert(const StoredObject &object) {
  std::lock_guard lock(EngineMutex());
  EnsureEngine();
  Frame frame;
  const term_t module = Atom(state_->module);
  if (state_->ids.count(object.id))
    Call("percas_kb_forget", {module, Atom(object.id)});
  const module_t m = PL_new_module(PL_new_atom(state_->module.c_str()));
  const term_t o = Atom(object.id);
  const auto add = [&](term_t fact) {
    Check(PL_assert(fact, m, PL_ASSERTZ), "asserting a fact");
  };
  add(Compound("object", {o}));
  add(Compound("state", {o, Atom(object.state)}));
  add(Compound("seen", {o, Int(object.last_seen_ns)}));
  add(Compound("first_seen", {o, Int(object.first_seen_ns)}));
  const auto &p = object.pose;
  add(Compound("pose",
               {o, Atom(p.frame),
                List({Float(p.position.x()), Float(p.position.y()),
                      Float(p.position.z())}),
                List({Float(p.orientation[0]), Float(p.orientation[1]),
                      Float(p.orientation[2]), Float(p.orientation[3])})}));
  if (p.extent.z() > 0) {
    add(Compound("extent", {o, List({Float(p.extent.x()), Float(p.extent.y()), Float(p.extent.z())})}));
  }
  for (const ObjectAttribute &a : object.attributes) {
    const term_t value = a.numeric() ? Float(a.number) : Atom(a.value);
    if (a.numeric() && std::isnan(a.number))
      continue;
    // A key the catalogue does not know (a plugin not loaded now) still
    // shows in attribute/6, but gets no predicate of its own.
    for (const auto &k : state_->keys) {
      if (k != a.key)
        continue;
      add(Compound(a.key.c_str(), {o, value}));
      if (!a.numeric())
        add(Compound("by_state", {Atom(a.key), value, Atom(object.state), o}));
    }
    add(Compound("attribute", {o, Atom(a.key), value, Float(a.confidence),
                               Atom(a.annotator), Int(a.stamp_ns)}));
  }
  state_->ids.insert(object.id);
}

void KnowledgeBase::AssertMap(const SemanticMap &map) {
  std::lock_guard lock(EngineMutex());
  EnsureEngine();
  Frame frame;
  const module_t m = PL_new_module(PL_new_atom(state_->module.c_str()));
  const auto replace = [&](const char *name, int arity) {
    // retractall(M:Name(_, ...)): the previous map's facts go.
    const term_t head = PL_new_term_ref();
    const atom_t a = PL_new_atom(name);
    Check(PL_put_functor(head, PL_new_functor(a, static_cast<std::size_t>(arity))), "building a term");
    PL_unregister_atom(a);
    const term_t qualified = Compound(":", {Atom(state_->module), head});
    const predicate_t retractall = PL_predicate("retractall", 1, "system");
    Check(PL_call_predicate(nullptr, PL_Q_NODEBUG | PL_Q_CATCH_EXCEPTION, retractall, qualified),
          "replacing the map's facts");
  };
  replace("region", 4);
  replace("expected", 3);
  const auto add = [&](term_t fact) { Check(PL_assert(fact, m, PL_ASSERTZ), "asserting a fact"); };
  const auto vector = [](const Eigen::Vector3d &v) { return List({Float(v.x()), Float(v.y()), Float(v.z())}); };
  for (const SemanticRegion &r : map.regions) {
    add(Compound("region", {Atom(r.name), vector(r.center), vector(r.size), Float(r.yaw)}));
  }
  for (const ExpectedObject &e : map.expected) {
    std::vector<term_t> evidence;
    for (const auto &[key, value] : e.where) evidence.push_back(Compound(":", {Atom(key), Atom(value)}));
    add(Compound("expected", {Atom(e.name), Atom(e.region), List(evidence)}));
  }
}

void KnowledgeBase::Retract(const std::string &id) {
  std::lock_guard lock(EngineMutex());
  EnsureEngine();
  Frame frame;
  Call("percas_kb_forget", {Atom(state_->module), Atom(id)});
  state_->ids.erase(id);
}

void KnowledgeBase::Sync(const PerceptualMemory &memory) {
  const std::vector<StoredObject> objects = memory.ListObjects();
  {
    std::lock_guard lock(EngineMutex());
    EnsureEngine();
    Frame frame;
    const term_t any = PL_new_term_ref(); // unbound: every object
    Call("percas_kb_forget", {Atom(state_->module), any});
    state_->ids.clear();
  }
  for (const StoredObject &o : objects)
    Assert(o);
}

std::function<void(const StoredObject &)>
KnowledgeBase::Following(PerceptualMemory &memory,
                         std::function<void(const StoredObject &)> store) {
  return [this, &memory, store = std::move(store)](const StoredObject &o) {
    // Stored first: a fact is never ahead of what memory holds.
    if (store) {
      store(o);
    } else {
      memory.PutObject(o);
    }
    Assert(o);
  };
}

void KnowledgeBase::LoadRules(const std::string &path) {
  std::ifstream in(path);
  if (!in)
    throw ConfigError(path + ": cannot read the rule file");
  std::stringstream text;
  text << in.rdbuf();
  LoadRulesText(text.str(), path);
}

void KnowledgeBase::LoadRulesText(const std::string &text,
                                  const std::string &origin) {
  std::lock_guard lock(EngineMutex());
  EnsureEngine();
  Frame frame;
  const term_t error = PL_new_term_ref();
  if (!Call("percas_kb_load",
            {Atom(state_->module), String(text), Atom(origin), error})) {
    throw ConfigError(origin + ": the rules did not load");
  }
  ThrowIfError(error, "");
}

KnowledgeBaseAnswer KnowledgeBase::Ask(const std::string &goal,
                                       std::size_t max_solutions,
                                       std::int64_t max_inferences) const {
  std::lock_guard lock(EngineMutex());
  EnsureEngine();
  Frame frame;
  const term_t names = PL_new_term_ref(), rows = PL_new_term_ref(),
               error = PL_new_term_ref();
  if (!Call("percas_kb_ask", {Atom(state_->module), String(goal),
                              Int(static_cast<std::int64_t>(max_solutions)),
                              Int(max_inferences), names, rows, error})) {
    throw ConfigError("Prolog: the goal '" + goal + "' could not be run");
  }
  ThrowIfError(error, "Prolog: ");
  KnowledgeBaseAnswer answer;
  const term_t head = PL_new_term_ref(), list = PL_copy_term_ref(names);
  while (PL_get_list(list, head, list))
    answer.variables.push_back(Text(head));
  std::unordered_set<std::string> named;
  const auto note_object = [&](term_t t) {
    if (!PL_is_atom(t))
      return;
    std::string id = Text(t);
    if (state_->ids.count(id) && named.insert(id).second)
      answer.objects.push_back(std::move(id));
  };
  const term_t row = PL_new_term_ref(), value = PL_new_term_ref(),
               item = PL_new_term_ref(), rest_rows = PL_copy_term_ref(rows);
  while (PL_get_list(rest_rows, row, rest_rows)) {
    std::vector<std::string> solution;
    while (PL_get_list(row, value, row)) {
      solution.push_back(Text(value));
      note_object(value);
      if (PL_is_list(value)) {
        const term_t elements = PL_copy_term_ref(value);
        while (PL_get_list(elements, item, elements))
          note_object(item);
      }
    }
    answer.solutions.push_back(std::move(solution));
  }
  const term_t examined = PL_new_term_ref();
  std::int64_t n = 0;
  if (Call("percas_kb_examined", {examined}) && PL_get_int64(examined, &n))
    answer.examined = n;
  return answer;
}

} // namespace percas
