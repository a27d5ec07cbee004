#pragma once

#include <cstdint>
#include <string>

namespace percas::detail {

// Recovers an acquisition time from a frame's file stem, where the recorder
// put one: 16-19 digits of nanoseconds since the epoch (rgb_1522249987296654516)
// or YYYYMMDDTHHMMSS.ffffff (PCL's grabber). 0 when there is none.
std::int64_t StampFromStem(const std::string& stem);

}  // namespace percas::detail
