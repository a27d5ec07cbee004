#pragma once

#include <memory>
#include <string>

#include "percas/io/frame_source.h"
#include "percas/memory/perceptual_memory.h"

namespace percas {

// True for inputs that name a perceptual memory (sqlite:PATH, mongodb://...)
// rather than files.
bool IsMemoryUri(const std::string& input) noexcept;

// Stored scenes read back as frames, in time order (optionally a time
// range), each with its views, hypotheses and annotations, layers applied,
// and its origin set, so that what a replay adds is stored as a layer of the
// same scene. Throws IoError when the memory cannot be opened or holds no
// scene in the range.
std::unique_ptr<FrameSource> OpenMemorySource(const std::string& uri, const Registry& registry,
                                              const SceneQuery& query = {});

}  // namespace percas
