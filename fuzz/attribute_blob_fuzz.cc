// The attribute blob of an object's summary row (src/memory/attribute_blob.h),
// read from memory files a user or a crash may have damaged.
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "fuzz_support.h"
#include "memory/attribute_blob.h"

namespace {

bool Same(const percas::ObjectAttribute& a, const percas::ObjectAttribute& b) {
  const bool numbers = (std::isnan(a.number) && std::isnan(b.number)) || a.number == b.number;
  const bool confidences = (std::isnan(a.confidence) && std::isnan(b.confidence)) || a.confidence == b.confidence;
  return a.key == b.key && a.value == b.value && numbers && confidences && a.annotator == b.annotator &&
         a.frame_index == b.frame_index && a.frame_id == b.frame_id && a.stamp_ns == b.stamp_ns;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace percas;
  percas::fuzz::RefusedCleanly("m.db: stored object 'o': damaged attribute blob", [&] {
    std::vector<ObjectAttribute> decoded;
    DecodeAttributeBlob(data, size, "m.db: stored object 'o'", decoded);
    // What decodes must encode to a blob that decodes to the same.
    const std::vector<std::uint8_t> again = EncodeAttributeBlob(decoded);
    std::vector<ObjectAttribute> back;
    DecodeAttributeBlob(again.data(), again.size(), "re-encoded", back);
    bool same = back.size() == decoded.size();
    for (std::size_t k = 0; same && k < back.size(); ++k) same = Same(back[k], decoded[k]);
    if (!same) {
      std::fprintf(stderr, "attribute blob: a decoded blob re-encodes to different attributes\n");
      std::abort();
    }
  });
  return 0;
}
