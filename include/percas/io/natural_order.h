#pragma once

#include <string_view>

namespace percas {

// "frame2" < "frame10": runs of digits compare by value.
bool NaturalLess(std::string_view a, std::string_view b) noexcept;

}  // namespace percas
