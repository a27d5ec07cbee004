#pragma once

#include <cstdint>

namespace percas {

// A reference from one feature structure to another annotation in the same
// CAS, by the annotation id the CAS assigned (0 = no reference).
struct FsRef {
  std::uint64_t id = 0;

  bool valid() const noexcept { return id != 0; }
  bool operator==(const FsRef& other) const = default;
};

}  // namespace percas
