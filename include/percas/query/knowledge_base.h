#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace percas {

class AttributeCatalogue;
class PerceptualMemory;
struct SemanticMap;
struct StoredObject;

// What a Prolog goal proved: its named variables and, per solution, each
// one's binding as Prolog writes it (atoms unquoted), plus the remembered
// objects the bindings name (an atom, or an element of a list, that is an
// object's identity), in the order they first appear.
struct KnowledgeBaseAnswer {
  std::vector<std::string> variables;
  std::vector<std::vector<std::string>> solutions;
  std::vector<std::string> objects;
  // Remembered objects whose facts detect/2 compared (the candidates its
  // first evidence produced); 0 for goals that do not call detect/2.
  std::int64_t examined = 0;
};

// The perceptual memory as Prolog facts, with the user's rules over them
// (docs/queries.md#prolog), on an embedded SWI-Prolog. Per remembered object:
//   object(O), state(O, present), seen(O, LastNs), first_seen(O, FirstNs),
//   pose(O, Frame, [X, Y, Z], [QX, QY, QZ, QW]), extent(O, [Long, Short, Height]),
//   color(O, red), volume_l(O, 0.4), ... (one predicate per attribute key),
//   attribute(O, Key, Value, Confidence, Annotator, StampNs),
// per region and expected object of a semantic map (AssertMap):
//   region(Name, [CX, CY, CZ], [SX, SY, SZ], Yaw), expected(Name, Region, [Key:Value, ...]),
// and the library's rules: detect(+Evidence, -Objects), confidence/4,
// on/2, next_to/2, distance/3, left_of/3 and right_of/3 (from a viewer
// [X, Y, Z]; /2 in the sensor frame), inside/2, in_place/2, misplaced/2,
// missing/1 (spatial_relation.h's geometry, expectations.h's meaning).
// Each knowledge base is its own Prolog module,
// so two never share facts; calls are serialised on one engine.
//
// Every Prolog error (a syntax error in a rule file or goal, an unknown
// predicate, a resource limit, a goal that exceeds the inference budget)
// is thrown as ConfigError with Prolog's message; none ends the process.
class KnowledgeBase {
 public:
  // Whether this build embeds SWI-Prolog (PERCAS_WITH_PROLOG).
  static bool Available() noexcept;

  // The attribute predicates are the catalogue's keys; a key without facts
  // fails instead of raising an unknown-procedure error. Throws ConfigError
  // when the build has no Prolog.
  explicit KnowledgeBase(const AttributeCatalogue& catalogue);
  ~KnowledgeBase();
  KnowledgeBase(const KnowledgeBase&) = delete;
  KnowledgeBase& operator=(const KnowledgeBase&) = delete;

  // Asserts an object's facts, replacing any it had.
  void Assert(const StoredObject& object);
  void Retract(const std::string& id);
  // Asserts the map's regions and expected objects, replacing a previous map's.
  void AssertMap(const SemanticMap& map);
  // Replaces every object's facts with what `memory` remembers now.
  void Sync(const PerceptualMemory& memory);
  // A Services::put_object for a run: hands each object belief to `store`
  // (the run's writer; empty: `memory`'s PutObject), then asserts it here,
  // so that the facts follow the memory frame by frame. The knowledge base
  // must outlive the run; asserting is thread-safe.
  std::function<void(const StoredObject&)> Following(PerceptualMemory& memory,
                                                     std::function<void(const StoredObject&)> store = {});
  std::size_t size() const noexcept;  // objects with facts

  // Loads the clauses and directives of a rule file into this knowledge
  // base. Throws ConfigError "FILE:LINE:COLUMN: Syntax error: ..." and adds
  // nothing from a file that does not read.
  void LoadRules(const std::string& path);
  // The same from text (`origin` names it in messages).
  void LoadRulesText(const std::string& text, const std::string& origin);

  // Proves `goal` (Prolog text such as "detect([color:red], Objects)" or
  // "ketchup(O)"), up to `max_solutions` solutions, within
  // `max_inferences` (a runaway rule is an error, not a hang).
  KnowledgeBaseAnswer Ask(const std::string& goal, std::size_t max_solutions = 10000,
                          std::int64_t max_inferences = 100'000'000) const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace percas
