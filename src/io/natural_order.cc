#include "percas/io/natural_order.h"

#include <cctype>

namespace percas {

bool NaturalLess(std::string_view a, std::string_view b) noexcept {
  std::size_t i = 0, j = 0;
  auto digit = [](char c) { return std::isdigit(static_cast<unsigned char>(c)) != 0; };
  while (i < a.size() && j < b.size()) {
    if (digit(a[i]) && digit(b[j])) {
      std::size_t ia = i, jb = j;
      while (ia < a.size() && a[ia] == '0') ++ia;  // leading zeros do not change the value
      while (jb < b.size() && b[jb] == '0') ++jb;
      std::size_t ea = ia, eb = jb;
      while (ea < a.size() && digit(a[ea])) ++ea;
      while (eb < b.size() && digit(b[eb])) ++eb;
      if (ea - ia != eb - jb) return ea - ia < eb - jb;
      for (std::size_t k = 0; k < ea - ia; ++k) {
        if (a[ia + k] != b[jb + k]) return a[ia + k] < b[jb + k];
      }
      if (ea - i != eb - j) return ea - i < eb - j;  // fewer leading zeros first
      i = ea;
      j = eb;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

}  // namespace percas
