// The compact attribute blob the embedded store answers queries from: it is
// read from files, so every damaged form must be a named error.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "memory/attribute_blob.h"
#include "percas/error.h"

namespace percas {
namespace {

std::vector<ObjectAttribute> SomeAttributes() {
  std::vector<ObjectAttribute> out;
  ObjectAttribute colour;
  colour.key = "color";
  colour.value = "red";
  colour.confidence = 0.75f;
  colour.annotator = "ColorAnnotator";
  colour.frame_index = 41;
  colour.frame_id = "frame_0041";
  colour.stamp_ns = 1'700'000'000'123'456'789LL;
  out.push_back(colour);
  ObjectAttribute volume;
  volume.key = "volume_l";
  volume.number = 0.3725;
  volume.confidence = 1.0f;
  volume.annotator = "a step whose name is longer than the small-string buffer";
  volume.frame_index = -3;  // negative numbers survive the zigzag coding
  volume.stamp_ns = -17;
  out.push_back(volume);
  ObjectAttribute unknown;  // a numeric value not known: NaN
  unknown.key = "mass_kg";
  out.push_back(unknown);
  return out;
}

TEST(AttributeBlob, RoundTripsEveryFieldExactly) {
  const auto attributes = SomeAttributes();
  const auto blob = EncodeAttributeBlob(attributes);
  std::vector<ObjectAttribute> back;
  DecodeAttributeBlob(blob.data(), blob.size(), "m.db: stored object 'o'", back);
  ASSERT_EQ(back.size(), attributes.size());
  for (std::size_t k = 0; k < back.size(); ++k) {
    EXPECT_EQ(back[k].key, attributes[k].key);
    EXPECT_EQ(back[k].value, attributes[k].value);
    if (std::isnan(attributes[k].number)) {
      EXPECT_TRUE(std::isnan(back[k].number));
    } else {
      EXPECT_EQ(back[k].number, attributes[k].number);
    }
    EXPECT_EQ(back[k].confidence, attributes[k].confidence);
    EXPECT_EQ(back[k].annotator, attributes[k].annotator);
    EXPECT_EQ(back[k].frame_index, attributes[k].frame_index);
    EXPECT_EQ(back[k].frame_id, attributes[k].frame_id);
    EXPECT_EQ(back[k].stamp_ns, attributes[k].stamp_ns);
  }
  // A symbolic value carries no number, as in the attribute rows.
  EXPECT_TRUE(std::isnan(back[0].number));
  std::vector<ObjectAttribute> none;
  const auto empty = EncodeAttributeBlob({});
  DecodeAttributeBlob(empty.data(), empty.size(), "m.db", none);
  EXPECT_TRUE(none.empty());
}

// Found by the fuzz target: a foreign blob may give a symbolic value a
// number, which the attribute rows could never hold; it is dropped.
TEST(AttributeBlob, ASymbolicValueNeverCarriesANumber) {
  std::vector<ObjectAttribute> one(1);
  one[0].key = "color";
  one[0].value = "red";
  auto blob = EncodeAttributeBlob(one);
  // layout version, count, "color", "red", then the number's 8 bytes
  const std::size_t number_at = 1 + 1 + 6 + 4;
  const double planted = 1.5;
  std::uint64_t bits;
  std::memcpy(&bits, &planted, sizeof bits);
  for (int k = 0; k < 8; ++k) blob[number_at + static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(bits >> (8 * k));
  std::vector<ObjectAttribute> back;
  DecodeAttributeBlob(blob.data(), blob.size(), "m.db", back);
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0].value, "red");
  EXPECT_TRUE(std::isnan(back[0].number)) << back[0].number;
}

TEST(AttributeBlob, EveryTruncationAndCorruptionIsANamedErrorOrAValidDecode) {
  const auto blob = EncodeAttributeBlob(SomeAttributes());
  const std::string what = "m.db: stored object 'obj-7'";
  for (std::size_t size = 0; size < blob.size(); ++size) {
    std::vector<ObjectAttribute> out;
    try {
      DecodeAttributeBlob(blob.data(), size, what, out);
      ADD_FAILURE() << "a blob cut to " << size << " of " << blob.size() << " bytes decoded";
    } catch (const IoError& e) {
      EXPECT_EQ(std::string(e.what()).rfind(what + ": damaged attribute blob: its ", 0), 0u) << e.what();
    }
  }
  std::vector<std::uint8_t> longer = blob;
  longer.push_back(0);
  std::vector<ObjectAttribute> out;
  EXPECT_THROW(DecodeAttributeBlob(longer.data(), longer.size(), what, out), IoError);
  // A count of 2^60 must not be trusted before reading.
  const std::vector<std::uint8_t> huge = {1, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x10};
  EXPECT_THROW(DecodeAttributeBlob(huge.data(), huge.size(), what, out), IoError);
  // Random byte flips: either an error or some attributes, never a crash.
  std::mt19937 rng(5);
  for (int trial = 0; trial < 20000; ++trial) {
    std::vector<std::uint8_t> damaged = blob;
    damaged[rng() % damaged.size()] = static_cast<std::uint8_t>(rng());
    std::vector<ObjectAttribute> decoded;
    try {
      DecodeAttributeBlob(damaged.data(), damaged.size(), what, decoded);
      EXPECT_LE(decoded.size(), damaged.size() / 17);
    } catch (const IoError&) {
    }
  }
}

}  // namespace
}  // namespace percas
