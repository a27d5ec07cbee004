#pragma once

// Internal: general libbson helpers of the memory (owned and vector-backed
// documents, blobs with dtype and shape, ObjectIds, checked field access).
// The type-system visitors are in bson_features.h. Kept out of include/ so
// that the public headers stay free of libbson.

#include <bson/bson.h>

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "percas/types/scalar_type.h"

namespace percas::bson_detail {

// A bson_t on the stack that cleans up after itself.
class OwnedBson {
 public:
  OwnedBson() { bson_init(&doc_); }
  ~OwnedBson() { bson_destroy(&doc_); }
  OwnedBson(const OwnedBson&) = delete;
  OwnedBson& operator=(const OwnedBson&) = delete;
  bson_t* get() noexcept { return &doc_; }
  std::vector<std::uint8_t> Bytes() const;

 private:
  bson_t doc_;
};

// A document built straight into a std::vector reserved for its expected
// size: a VGA scene is 10 MB, and growing a bson_t by doubling and then
// copying it out would copy it three times.
class VectorBson {
 public:
  explicit VectorBson(std::size_t expected_bytes);
  ~VectorBson();
  VectorBson(const VectorBson&) = delete;
  VectorBson& operator=(const VectorBson&) = delete;
  bson_t* get() noexcept { return doc_; }
  std::vector<std::uint8_t> Release();  // the finished document

 private:
  static void* Grow(void* memory, std::size_t bytes, void* self);
  std::vector<std::uint8_t> bytes_;
  std::uint8_t* buffer_ = nullptr;
  std::size_t buffer_size_ = 0;
  bson_t* doc_ = nullptr;
};

// Appends {dtype, shape, byte_order, encoding, data} under `key`.
void AppendBlob(bson_t* parent, const std::string& key, ScalarType dtype, const std::vector<std::int64_t>& shape,
                const std::uint8_t* data, std::size_t bytes, const char* encoding = "raw");

struct Blob {
  ScalarType dtype = ScalarType::kUInt8;
  std::vector<std::int64_t> shape;
  std::string encoding;
  const std::uint8_t* data = nullptr;  // points into the document
  std::uint32_t size = 0;
};
// Reads a blob document; throws TypeError naming `path` when it is not one
// (or, for encoding raw, when its byte count disagrees with dtype and shape).
Blob ReadBlob(const bson_iter_t& iter, const std::string& path);


// A fresh ObjectId as 24 hex digits (the time is SystemClockNs, services.h).
std::string NewObjectIdHex();
// An ObjectId as 24 hex digits, and one appended from them (TypeError naming
// `what` when they are not 24 hex digits).
std::string ObjectIdHex(const bson_oid_t& oid);
void AppendObjectId(bson_t* doc, const char* key, const std::string& hex, const char* what);

// Validated view of untrusted bytes as a document; throws TypeError.
void InitStaticChecked(bson_t* doc, const std::uint8_t* data, std::size_t size, const std::string& what);

// "path.name" (or "name" at the root), and array keys "0", "1", ...
std::string JoinPath(const std::string& path, std::string_view name);
std::string IndexKey(std::uint32_t i);
// Throws TypeError: `path` holds another BSON type than `expected`.
[[noreturn]] void WrongType(const bson_iter_t& it, const std::string& path, const char* expected);

// Typed field access with errors that name `path.key`.
bson_iter_t RequireField(const bson_iter_t& doc, const char* key, const std::string& path);
bool FindField(const bson_iter_t& doc, const char* key, bson_iter_t* out);
std::string ReadString(const bson_iter_t& iter, const std::string& path);
std::int64_t ReadInteger(const bson_iter_t& iter, const std::string& path);
double ReadNumber(const bson_iter_t& iter, const std::string& path);
bson_iter_t Recurse(const bson_iter_t& iter, bool array, const std::string& path);

}  // namespace percas::bson_detail
