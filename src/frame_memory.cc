#include "percas/frame_memory.h"

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace percas {

bool RetainFreedFrameMemory() noexcept {
#if defined(__GLIBC__)
  // 32 MiB is the largest mmap threshold glibc accepts on 64-bit; blocks
  // below it come from the heap, which is then trimmed only past 1 GiB.
  const bool mmap_ok = mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024) == 1;
  const bool trim_ok = mallopt(M_TRIM_THRESHOLD, 1024 * 1024 * 1024) == 1;
  return mmap_ok && trim_ok;
#else
  return false;
#endif
}

}  // namespace percas
