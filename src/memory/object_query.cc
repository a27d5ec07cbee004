#include "percas/memory/object_query.h"

#include <algorithm>
#include <cmath>

#include "percas/memory/perceptual_memory.h"
#include "percas/typesystem/object_belief.h"

namespace percas {

bool AttributeConstraint::Holds(const std::string& symbol, double x) const noexcept {
  if (!numeric()) {
    if (symbol.empty()) return false;
    return op == Op::kNe ? symbol != value : symbol == value;
  }
  if (!symbol.empty() || std::isnan(x)) return false;
  switch (op) {
    case Op::kEq: return x == number;
    case Op::kNe: return x != number;
    case Op::kLt: return x < number;
    case Op::kLe: return x <= number;
    case Op::kGt: return x > number;
    case Op::kGe: return x >= number;
  }
  return false;
}

namespace {

// The best confidence among the object's values of the key that satisfy
// `c`; negative when none does. "Not red" holds when the object has values
// of the key and none is red (unknown is not "not red").
double Satisfied(const AttributeConstraint& c, const std::vector<ObjectAttribute>& attributes) {
  const bool not_symbol = c.op == AttributeConstraint::Op::kNe && !c.numeric();
  double best = -1;
  for (const auto& a : attributes) {
    if (a.key != c.key) continue;
    if (not_symbol && a.value == c.value) return -1;
    if (not_symbol || c.Holds(a.value, a.number)) best = std::max(best, static_cast<double>(a.confidence));
  }
  return best;
}

// A copy of a const value, the value itself (moved) of a mutable one.
template <typename T>
T Take(const T& x) { return x; }
template <typename T>
T Take(T& x) { return std::move(x); }

// Objects is a const or a movable vector: the latter's values move into
// the answer instead of being copied.
template <typename Objects>
ObjectQueryResult Match(Objects&& objects, const ObjectQuery& query) {
  ObjectQueryResult result;
  result.objects.reserve(objects.size());
  for (auto& o : objects) {
    if (!query.states.empty() && std::find(query.states.begin(), query.states.end(), o.state) == query.states.end()) {
      continue;
    }
    if (o.last_seen_ns < query.seen_after_ns || o.last_seen_ns > query.seen_before_ns) continue;
    ++result.examined;
    int matched = 0;
    double score = 0;
    for (const auto& c : query.where) {
      const double confidence = Satisfied(c, o.attributes);
      if (confidence >= 0) {
        ++matched;
        score += confidence;
      }
    }
    const int needed = query.partial ? std::min<int>(1, static_cast<int>(query.where.size()))
                                     : static_cast<int>(query.where.size());
    if (matched < needed) continue;
    ObjectMatch m;
    m.id = Take(o.id);
    m.state = Take(o.state);
    m.first_seen_ns = o.first_seen_ns;
    m.last_seen_ns = o.last_seen_ns;
    m.pose = o.pose;
    m.attributes = Take(o.attributes);
    m.matched = matched;
    m.score = score;
    result.objects.push_back(std::move(m));
  }
  RankMatches(result.objects);
  KeepPage(result.objects, query.offset, query.limit);
  return result;
}

}  // namespace

ObjectQueryResult MatchObjects(const std::vector<StoredObject>& objects, const ObjectQuery& query) {
  return Match(objects, query);
}

ObjectQueryResult MatchObjects(std::vector<StoredObject>&& objects, const ObjectQuery& query) {
  return Match(objects, query);
}

void KeepPage(std::vector<ObjectMatch>& ranked, std::size_t offset, std::size_t limit) {
  ranked.erase(ranked.begin(), ranked.begin() + static_cast<std::ptrdiff_t>(std::min(offset, ranked.size())));
  if (limit && ranked.size() > limit) ranked.resize(limit);
}

void RankMatches(std::vector<ObjectMatch>& matches) {
  std::sort(matches.begin(), matches.end(), [](const ObjectMatch& a, const ObjectMatch& b) {
    if (a.matched != b.matched) return a.matched > b.matched;
    if (a.score != b.score) return a.score > b.score;
    if (a.last_seen_ns != b.last_seen_ns) return a.last_seen_ns > b.last_seen_ns;
    return a.id < b.id;
  });
}

std::vector<const AttributeConstraint*> IndexedEvidences(const ObjectQuery& query) {
  std::vector<const AttributeConstraint*> indexed;
  for (const auto& c : query.where) {
    if (c.numeric() || c.op == AttributeConstraint::Op::kEq) indexed.push_back(&c);
  }
  if (query.partial && indexed.size() < query.where.size()) indexed.clear();
  return indexed;
}

const std::vector<std::string>& ObjectStateNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const auto name : PercasEnumNames(ObjectState{})) out.emplace_back(name);
    return out;
  }();
  return names;
}

bool PerceptualMemory::MergeObjectAttributes(const std::string& id, const std::vector<ObjectAttribute>& attributes) {
  std::optional<StoredObject> object = FindObject(id);
  if (!object) return false;
  object->attributes = MergeAttributes(object->attributes, attributes);
  PutObject(*object);
  return true;
}

std::optional<StoredObject> PerceptualMemory::FindObject(const std::string& id) const {
  std::vector<StoredObject> objects = ListObjects();
  for (StoredObject& o : objects) {
    if (o.id == id) return std::move(o);
  }
  for (StoredObject& o : objects) {
    if (std::find(o.aliases.begin(), o.aliases.end(), id) != o.aliases.end()) return std::move(o);
  }
  return std::nullopt;
}

ObjectQueryResult PerceptualMemory::FindObjects(const ObjectQuery& query) const {
  return MatchObjects(ListObjects(), query);
}

}  // namespace percas
