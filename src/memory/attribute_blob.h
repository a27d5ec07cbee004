#pragma once

// Internal: an object's attributes with their provenance in one compact
// blob, the form the embedded store answers queries from (one row read per
// answer instead of one per attribute value).
//
// Layout, little-endian: byte 1 (the layout's version), a varint count,
// then per attribute: key, value (strings: varint length, bytes), number
// (IEEE-754 binary64 bits), confidence (binary32 bits), annotator, frame
// index (zigzag varint), frame id, stamp in ns (zigzag varint).

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "percas/memory/object_attribute.h"

namespace percas {

std::vector<std::uint8_t> EncodeAttributeBlob(const std::vector<ObjectAttribute>& attributes);

// Appends the blob's attributes to `out`; a damaged blob is an IoError
// that starts with `what` (the file and the object).
void DecodeAttributeBlob(const std::uint8_t* data, std::size_t size, const std::string& what,
                         std::vector<ObjectAttribute>& out);

}  // namespace percas
