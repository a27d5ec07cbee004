#include "percas/cas/view.h"

namespace percas {

std::optional<View> ParseView(std::string_view name) noexcept {
  const auto& names = PercasEnumNames(View{});
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return static_cast<View>(i);
  }
  return std::nullopt;
}

}  // namespace percas
