#include "bson_helpers.h"

#include <algorithm>
#include <bit>
#include <cstring>

#include "percas/error.h"

namespace percas::bson_detail {

static_assert(std::endian::native == std::endian::little,
              "stored blobs are little-endian: this host needs byte swapping in the codec");

namespace {

const char* BsonTypeName(bson_type_t t) {
  switch (t) {
    case BSON_TYPE_DOUBLE: return "double";
    case BSON_TYPE_UTF8: return "string";
    case BSON_TYPE_DOCUMENT: return "document";
    case BSON_TYPE_ARRAY: return "array";
    case BSON_TYPE_BINARY: return "binary";
    case BSON_TYPE_BOOL: return "bool";
    case BSON_TYPE_INT32: return "int32";
    case BSON_TYPE_INT64: return "int64";
    case BSON_TYPE_DATE_TIME: return "datetime";
    case BSON_TYPE_NULL: return "null";
    default: return "another BSON type";
  }
}

}  // namespace

std::string IndexKey(std::uint32_t i) { return std::to_string(i); }

std::string JoinPath(const std::string& path, std::string_view name) {
  return path.empty() ? std::string(name) : path + "." + std::string(name);
}

[[noreturn]] void WrongType(const bson_iter_t& it, const std::string& path, const char* expected) {
  throw TypeError(path + ": expected " + expected + ", found " + BsonTypeName(bson_iter_type(&it)));
}

VectorBson::VectorBson(std::size_t expected_bytes) {
  bytes_.resize(std::max<std::size_t>(expected_bytes, 4096));
  bytes_[0] = 5;  // an empty document: length 5, then the terminating zero
  bytes_[1] = bytes_[2] = bytes_[3] = bytes_[4] = 0;
  buffer_ = bytes_.data();
  buffer_size_ = bytes_.size();
  doc_ = bson_new_from_buffer(&buffer_, &buffer_size_, &VectorBson::Grow, this);
}

VectorBson::~VectorBson() {
  if (doc_) bson_destroy(doc_);
}

void* VectorBson::Grow(void*, std::size_t bytes, void* self) {
  auto* me = static_cast<VectorBson*>(self);
  me->bytes_.resize(bytes);
  return me->bytes_.data();
}

std::vector<std::uint8_t> VectorBson::Release() {
  const std::size_t length = doc_->len;
  bson_destroy(doc_);
  doc_ = nullptr;
  bytes_.resize(length);
  return std::move(bytes_);
}

std::vector<std::uint8_t> OwnedBson::Bytes() const {
  const std::uint8_t* data = bson_get_data(&doc_);
  return std::vector<std::uint8_t>(data, data + doc_.len);
}

void AppendBlob(bson_t* parent, const std::string& key, ScalarType dtype, const std::vector<std::int64_t>& shape,
                const std::uint8_t* data, std::size_t bytes, const char* encoding) {
  if (bytes > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max() - 1024)) {
    throw TypeError(key + ": " + std::to_string(bytes) + " bytes do not fit in one BSON binary field");
  }
  bson_t doc, dims;
  bson_append_document_begin(parent, key.c_str(), static_cast<int>(key.size()), &doc);
  const std::string_view name = ScalarTypeName(dtype);
  bson_append_utf8(&doc, "dtype", -1, name.data(), static_cast<int>(name.size()));
  bson_append_array_begin(&doc, "shape", -1, &dims);
  for (std::size_t i = 0; i < shape.size(); ++i) {
    bson_append_int64(&dims, IndexKey(static_cast<std::uint32_t>(i)).c_str(), -1, shape[i]);
  }
  bson_append_array_end(&doc, &dims);
  bson_append_utf8(&doc, "byte_order", -1, "little", -1);
  bson_append_utf8(&doc, "encoding", -1, encoding, -1);
  static const std::uint8_t kEmpty = 0;
  bson_append_binary(&doc, "data", -1, BSON_SUBTYPE_BINARY, bytes ? data : &kEmpty, static_cast<std::uint32_t>(bytes));
  bson_append_document_end(parent, &doc);
}

Blob ReadBlob(const bson_iter_t& iter, const std::string& path) {
  const bson_iter_t doc = Recurse(iter, false, path);
  Blob blob;
  const std::string dtype = ReadString(RequireField(doc, "dtype", path), path + ".dtype");
  if (!ParseScalarType(dtype, &blob.dtype)) throw TypeError(path + ".dtype: unknown dtype '" + dtype + "'");
  const std::string order = ReadString(RequireField(doc, "byte_order", path), path + ".byte_order");
  if (order != "little") throw TypeError(path + ".byte_order: '" + order + "' (only little-endian is stored)");
  blob.encoding = ReadString(RequireField(doc, "encoding", path), path + ".encoding");
  bson_iter_t dims = Recurse(RequireField(doc, "shape", path), true, path + ".shape");
  std::uint64_t elements = 1;
  while (bson_iter_next(&dims)) {
    const std::int64_t d = ReadInteger(dims, path + ".shape");
    if (d < 0 || d > (std::int64_t{1} << 40)) throw TypeError(path + ".shape: dimension " + std::to_string(d));
    blob.shape.push_back(d);
    elements *= static_cast<std::uint64_t>(d);
    if (elements > (std::uint64_t{1} << 40)) throw TypeError(path + ".shape: too many elements");
  }
  // An array without dimensions holds nothing (NumericArray's convention):
  // what an annotator left unset must read back as it was stored.
  if (blob.shape.empty()) elements = 0;
  const bson_iter_t data = RequireField(doc, "data", path);
  if (!BSON_ITER_HOLDS_BINARY(&data)) WrongType(data, path + ".data", "binary");
  bson_subtype_t subtype;
  bson_iter_binary(&data, &subtype, &blob.size, &blob.data);
  if (blob.encoding == "raw" && elements * ScalarTypeSize(blob.dtype) != blob.size) {
    throw TypeError(path + ".data: " + std::to_string(blob.size) + " bytes, but " + dtype + " with this shape needs " +
                    std::to_string(elements * ScalarTypeSize(blob.dtype)));
  }
  return blob;
}

std::string NewObjectIdHex() {
  bson_oid_t oid;
  bson_oid_init(&oid, nullptr);
  return ObjectIdHex(oid);
}

std::string ObjectIdHex(const bson_oid_t& oid) {
  char hex[25];
  bson_oid_to_string(&oid, hex);
  return hex;
}

void AppendObjectId(bson_t* doc, const char* key, const std::string& hex, const char* what) {
  if (!bson_oid_is_valid(hex.c_str(), hex.size())) {
    throw TypeError(std::string(what) + " '" + hex + "' is not 24 hex digits (a BSON ObjectId)");
  }
  bson_oid_t oid;
  bson_oid_init_from_string(&oid, hex.c_str());
  bson_append_oid(doc, key, -1, &oid);
}

void InitStaticChecked(bson_t* doc, const std::uint8_t* data, std::size_t size, const std::string& what) {
  if (!data || size < 5 || !bson_init_static(doc, data, size)) {
    throw TypeError(what + ": not a BSON document (" + std::to_string(size) + " bytes, length prefix disagrees)");
  }
  std::size_t offset = 0;
  if (!bson_validate(doc, BSON_VALIDATE_UTF8, &offset)) {
    throw TypeError(what + ": corrupt BSON document (first bad byte near offset " + std::to_string(offset) + ")");
  }
}

bool FindField(const bson_iter_t& doc, const char* key, bson_iter_t* out) {
  *out = doc;
  return bson_iter_find(out, key);
}

bson_iter_t RequireField(const bson_iter_t& doc, const char* key, const std::string& path) {
  bson_iter_t it;
  if (!FindField(doc, key, &it)) throw TypeError(JoinPath(path, key) + ": missing");
  return it;
}

std::string ReadString(const bson_iter_t& it, const std::string& path) {
  if (!BSON_ITER_HOLDS_UTF8(&it)) WrongType(it, path, "string");
  std::uint32_t length = 0;
  const char* s = bson_iter_utf8(&it, &length);
  return std::string(s, length);
}

std::int64_t ReadInteger(const bson_iter_t& it, const std::string& path) {
  if (BSON_ITER_HOLDS_INT32(&it)) return bson_iter_int32(&it);
  if (BSON_ITER_HOLDS_INT64(&it)) return bson_iter_int64(&it);
  if (BSON_ITER_HOLDS_DOUBLE(&it)) {
    // Some MongoDB-compatible servers return int64 as double.
    const double x = bson_iter_double(&it);
    if (std::isfinite(x) && x == std::floor(x) && std::abs(x) < 9.2e18) return static_cast<std::int64_t>(x);
    throw TypeError(path + ": " + std::to_string(x) + " is not an integer");
  }
  WrongType(it, path, "an integer");
}

double ReadNumber(const bson_iter_t& it, const std::string& path) {
  if (BSON_ITER_HOLDS_DOUBLE(&it)) return bson_iter_double(&it);
  if (BSON_ITER_HOLDS_INT32(&it)) return bson_iter_int32(&it);
  if (BSON_ITER_HOLDS_INT64(&it)) return static_cast<double>(bson_iter_int64(&it));
  WrongType(it, path, "a number");
}

bson_iter_t Recurse(const bson_iter_t& it, bool array, const std::string& path) {
  if (array ? !BSON_ITER_HOLDS_ARRAY(&it) : !BSON_ITER_HOLDS_DOCUMENT(&it)) {
    WrongType(it, path, array ? "array" : "document");
  }
  bson_iter_t child;
  if (!bson_iter_recurse(&it, &child)) throw TypeError(path + ": unreadable " + (array ? "array" : "document"));
  return child;
}

}  // namespace percas::bson_detail
