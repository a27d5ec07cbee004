#include "attribute_blob.h"

#include <bit>
#include <limits>

#include "percas/error.h"

namespace percas {
namespace {

constexpr std::uint8_t kLayoutVersion = 1;

void PutVarint(std::vector<std::uint8_t>& out, std::uint64_t v) {
  while (v >= 0x80) {
    out.push_back(static_cast<std::uint8_t>(v | 0x80));
    v >>= 7;
  }
  out.push_back(static_cast<std::uint8_t>(v));
}

void PutSigned(std::vector<std::uint8_t>& out, std::int64_t v) {
  PutVarint(out, (static_cast<std::uint64_t>(v) << 1) ^ static_cast<std::uint64_t>(v >> 63));
}

void PutString(std::vector<std::uint8_t>& out, const std::string& s) {
  PutVarint(out, s.size());
  out.insert(out.end(), s.begin(), s.end());
}

template <class Bits>
void PutBits(std::vector<std::uint8_t>& out, Bits bits) {
  for (std::size_t k = 0; k < sizeof(Bits); ++k) out.push_back(static_cast<std::uint8_t>(bits >> (8 * k)));
}

class Reader {
 public:
  Reader(const std::uint8_t* data, std::size_t size, const std::string& what) : p_(data), end_(data + size), what_(what) {}

  std::uint64_t Varint(const char* field) {
    std::uint64_t v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      if (p_ == end_) Fail(field, "ends inside it");
      const std::uint8_t byte = *p_++;
      v |= static_cast<std::uint64_t>(byte & 0x7f) << shift;
      if (!(byte & 0x80)) return v;
    }
    Fail(field, "is not a varint");
  }
  std::int64_t Signed(const char* field) {
    const std::uint64_t v = Varint(field);
    return static_cast<std::int64_t>(v >> 1) ^ -static_cast<std::int64_t>(v & 1);
  }
  std::string String(const char* field) {
    const std::uint64_t n = Varint(field);
    if (n > static_cast<std::uint64_t>(end_ - p_)) Fail(field, "is longer than the blob");
    std::string s(reinterpret_cast<const char*>(p_), static_cast<std::size_t>(n));
    p_ += n;
    return s;
  }
  template <class Bits>
  Bits Fixed(const char* field) {
    if (static_cast<std::size_t>(end_ - p_) < sizeof(Bits)) Fail(field, "ends inside it");
    Bits bits = 0;
    for (std::size_t k = 0; k < sizeof(Bits); ++k) bits |= static_cast<Bits>(static_cast<Bits>(*p_++) << (8 * k));
    return bits;
  }
  std::size_t left() const noexcept { return static_cast<std::size_t>(end_ - p_); }
  [[noreturn]] void Fail(const char* field, const char* why) const {
    throw IoError(what_ + ": damaged attribute blob: its " + field + " " + why);
  }

 private:
  const std::uint8_t* p_;
  const std::uint8_t* end_;
  const std::string& what_;
};

}  // namespace

std::vector<std::uint8_t> EncodeAttributeBlob(const std::vector<ObjectAttribute>& attributes) {
  std::vector<std::uint8_t> out;
  out.reserve(8 + attributes.size() * 64);
  out.push_back(kLayoutVersion);
  PutVarint(out, attributes.size());
  for (const ObjectAttribute& a : attributes) {
    PutString(out, a.key);
    PutString(out, a.value);
    // What the attribute rows keep: a symbolic value has no number.
    const double number = a.numeric() ? a.number : std::numeric_limits<double>::quiet_NaN();
    PutBits(out, std::bit_cast<std::uint64_t>(number));
    PutBits(out, std::bit_cast<std::uint32_t>(a.confidence));
    PutString(out, a.annotator);
    PutSigned(out, a.frame_index);
    PutString(out, a.frame_id);
    PutSigned(out, a.stamp_ns);
  }
  return out;
}

void DecodeAttributeBlob(const std::uint8_t* data, std::size_t size, const std::string& what,
                         std::vector<ObjectAttribute>& out) {
  Reader in(data, size, what);
  if (size == 0 || data[0] != kLayoutVersion) in.Fail("layout version", "is not 1");
  in.Fixed<std::uint8_t>("layout version");
  const std::uint64_t count = in.Varint("count");
  // Each attribute takes at least 17 bytes: a bound before reserving.
  if (count > in.left() / 17) in.Fail("count", "exceeds what the blob can hold");
  out.reserve(out.size() + static_cast<std::size_t>(count));
  for (std::uint64_t k = 0; k < count; ++k) {
    ObjectAttribute a;
    a.key = in.String("key");
    a.value = in.String("value");
    a.number = std::bit_cast<double>(in.Fixed<std::uint64_t>("number"));
    // As encoding does: a symbolic value has no number (a foreign or
    // damaged blob may hold one).
    if (!a.value.empty()) a.number = std::numeric_limits<double>::quiet_NaN();
    a.confidence = std::bit_cast<float>(in.Fixed<std::uint32_t>("confidence"));
    a.annotator = in.String("annotator");
    a.frame_index = in.Signed("frame index");
    a.frame_id = in.String("frame id");
    a.stamp_ns = in.Signed("stamp");
    out.push_back(std::move(a));
  }
  if (in.left() != 0) in.Fail("end", "is followed by extra bytes");
}

}  // namespace percas
