#pragma once

namespace percas {

// Asks the C allocator to keep freed frame-sized blocks instead of returning
// them to the kernel. Every frame allocates and frees megabytes (clouds,
// normals, labels); with glibc's defaults those go back to the kernel and
// are faulted in again on the next frame, which measured here cost about a
// quarter of the tabletop loop. Process-wide, so the library never calls it
// on its own: the CLI and benchmarks do, and an executive may. Returns false
// where the allocator has no such knob (non-glibc).
bool RetainFreedFrameMemory() noexcept;

}  // namespace percas
