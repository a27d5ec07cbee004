#pragma once

#include <algorithm>
#include <cstddef>
#include <numeric>
#include <vector>

namespace percas::annotators {

// Disjoint sets over 0..n-1 with path halving. A set's representative is
// its smallest member, so representatives come in a reproducible order.
class UnionFind {
 public:
  explicit UnionFind(std::size_t n = 0) { Reset(n); }
  // n singletons again, keeping the memory (for repeated use in a loop).
  void Reset(std::size_t n) {
    parent_.resize(n);
    std::iota(parent_.begin(), parent_.end(), 0);
  }
  std::size_t Find(std::size_t x) {
    while (parent_[x] != x) x = parent_[x] = parent_[parent_[x]];
    return x;
  }
  void Unite(std::size_t a, std::size_t b) {
    a = Find(a);
    b = Find(b);
    if (a != b) parent_[std::max(a, b)] = std::min(a, b);
  }

 private:
  std::vector<std::size_t> parent_;
};

}  // namespace percas::annotators
