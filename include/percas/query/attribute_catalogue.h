#pragma once

#include <string>
#include <vector>

namespace percas {

class Registry;

// Every queryable attribute the registered annotators declare
// (Contract::Attribute) with its value domain: what a query may ask, so
// that a new plugin's attributes become queryable without touching the
// query code.
class AttributeCatalogue {
 public:
  struct Entry {
    std::string key;
    std::string feature;      // "<TypeName>.<feature>"
    std::string annotator;    // the (first) annotator declaring it
    std::string doc;
    bool numeric = false;
    bool list = false;        // the feature holds several values (colors)
    std::vector<std::string> values;  // the domain; empty: open (region names) or numeric
  };

  static AttributeCatalogue FromRegistry(const Registry& registry);

  const std::vector<Entry>& entries() const noexcept { return entries_; }
  const Entry* Find(const std::string& key) const noexcept;
  // "color, location, model, ...": for messages.
  std::string KeyList() const;

  void Add(Entry entry);

 private:
  std::vector<Entry> entries_;  // sorted by key
};

}  // namespace percas
