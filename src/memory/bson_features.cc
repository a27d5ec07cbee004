#include "bson_features.h"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <memory>
#include <limits>
#include <set>

#include "percas/error.h"

namespace percas::bson_detail {

static_assert(std::endian::native == std::endian::little,
              "stored blobs are little-endian: this host needs byte swapping in the codec");

namespace {

std::string IndexKey(std::uint32_t i) { return std::to_string(i); }

std::string Join(const std::string& path, std::string_view name) {
  return path.empty() ? std::string(name) : path + "." + std::string(name);
}

// ---------------------------------------------------------------- writer

class BsonWriter final : public FeatureVisitor {
 public:
  explicit BsonWriter(bson_t* root) { stack_.push_back({root, false, 0, ""}); }

  void VisitScalar(const Feature& f, ScalarType type, void* v) override {
    const Key k = NextKey(f);
    bson_t* d = stack_.back().doc;
    switch (type) {
      case ScalarType::kBool: bson_append_bool(d, k.data(), k.len(), *static_cast<bool*>(v)); break;
      case ScalarType::kInt8: bson_append_int32(d, k.data(), k.len(), *static_cast<std::int8_t*>(v)); break;
      case ScalarType::kUInt8: bson_append_int32(d, k.data(), k.len(), *static_cast<std::uint8_t*>(v)); break;
      case ScalarType::kInt16: bson_append_int32(d, k.data(), k.len(), *static_cast<std::int16_t*>(v)); break;
      case ScalarType::kUInt16: bson_append_int32(d, k.data(), k.len(), *static_cast<std::uint16_t*>(v)); break;
      case ScalarType::kInt32: bson_append_int32(d, k.data(), k.len(), *static_cast<std::int32_t*>(v)); break;
      case ScalarType::kUInt32: bson_append_int64(d, k.data(), k.len(), *static_cast<std::uint32_t*>(v)); break;
      case ScalarType::kInt64: bson_append_int64(d, k.data(), k.len(), *static_cast<std::int64_t*>(v)); break;
      case ScalarType::kUInt64:
        // Two's complement: values above INT64_MAX come back bit-exact.
        bson_append_int64(d, k.data(), k.len(), static_cast<std::int64_t>(*static_cast<std::uint64_t*>(v)));
        break;
      case ScalarType::kFloat32: bson_append_double(d, k.data(), k.len(), *static_cast<float*>(v)); break;
      case ScalarType::kFloat64: bson_append_double(d, k.data(), k.len(), *static_cast<double*>(v)); break;
    }
  }

  void VisitString(const Feature& f, std::string& value) override {
    const Key k = NextKey(f);
    if (!bson_utf8_validate(value.data(), value.size(), false)) {
      throw TypeError(k.path + ": string is not valid UTF-8 (BSON strings must be)");
    }
    bson_append_utf8(stack_.back().doc, k.data(), k.len(), value.data(), static_cast<int>(value.size()));
  }

  void VisitEnum(const Feature& f, int& index, const std::vector<std::string_view>& names) override {
    const Key k = NextKey(f);
    if (index < 0 || index >= static_cast<int>(names.size())) {
      throw TypeError(k.path + ": enum value " + std::to_string(index) + " has no name");
    }
    bson_append_utf8(stack_.back().doc, k.data(), k.len(), names[index].data(), static_cast<int>(names[index].size()));
  }

  void VisitMatrix(const Feature& f, const MatrixRef& m) override {
    const Key k = NextKey(f);
    bson_t array;
    bson_append_array_begin(stack_.back().doc, k.data(), k.len(), &array);
    const int n = m.rows * m.cols;
    for (int i = 0; i < n; ++i) {
      const std::string key = IndexKey(static_cast<std::uint32_t>(i));
      if (m.scalar == ScalarType::kInt32) {
        bson_append_int32(&array, key.c_str(), -1, static_cast<const std::int32_t*>(m.data)[i]);
      } else if (m.scalar == ScalarType::kFloat32) {
        bson_append_double(&array, key.c_str(), -1, static_cast<const float*>(m.data)[i]);
      } else {
        bson_append_double(&array, key.c_str(), -1, static_cast<const double*>(m.data)[i]);
      }
    }
    bson_append_array_end(stack_.back().doc, &array);
  }

  void VisitArray(const Feature& f, ArrayAccess& array) override {
    const Key k = NextKey(f);
    bson_t& child = children_.emplace_back(std::make_unique<Child>())->doc;
    bson_append_array_begin(stack_.back().doc, k.data(), k.len(), &child);
    stack_.push_back({&child, true, 0, k.path});
    for (std::size_t i = 0; i < array.size(); ++i) array.VisitElement(i, *this, f);
    stack_.pop_back();
    bson_append_array_end(stack_.back().doc, &child);
    children_.pop_back();
  }

  void VisitNumericArray(const Feature& f, NumericArray& a) override {
    const Key k = NextKey(f);
    AppendBlob(stack_.back().doc, k.key, a.dtype(), a.shape(), a.bytes().data(), a.bytes().size());
  }

  void VisitStruct(const Feature& f, StructAccess& value) override {
    const Key k = NextKey(f);
    bson_t& child = children_.emplace_back(std::make_unique<Child>())->doc;
    bson_append_document_begin(stack_.back().doc, k.data(), k.len(), &child);
    stack_.push_back({&child, false, 0, k.path});
    value.Accept(*this);
    stack_.pop_back();
    bson_append_document_end(stack_.back().doc, &child);
    children_.pop_back();
  }

  void VisitReference(const Feature& f, FsRef& ref) override {
    const Key k = NextKey(f);
    bson_append_int64(stack_.back().doc, k.data(), k.len(), static_cast<std::int64_t>(ref.id));
  }

 private:
  struct Frame {
    bson_t* doc;
    bool array;
    std::uint32_t next;
    std::string path;
  };
  struct Key {
    std::string key;
    std::string path;
    const char* data() const { return key.c_str(); }
    int len() const { return static_cast<int>(key.size()); }
  };
  Key NextKey(const Feature& f) {
    Frame& top = stack_.back();
    if (top.array) {
      const std::uint32_t i = top.next++;
      return {IndexKey(i), top.path + "[" + std::to_string(i) + "]"};
    }
    return {std::string(f.name), Join(top.path, f.name)};
  }

  std::vector<Frame> stack_;
  struct Child {
    bson_t doc;
  };
  std::vector<std::unique_ptr<Child>> children_;  // open sub-documents, at stable addresses
};

// ---------------------------------------------------------------- reader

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

[[noreturn]] void WrongType(const bson_iter_t& it, const std::string& path, const char* expected) {
  throw TypeError(path + ": expected " + expected + ", found " + BsonTypeName(bson_iter_type(&it)));
}

class BsonReader final : public FeatureVisitor {
 public:
  BsonReader(const bson_iter_t& doc, std::string path) { stack_.push_back({doc, false, path, {}}); }

  // Fields of the top-level document that no feature claimed.
  void CheckNoExtraFields() { CheckExtra(stack_.back()); }

  void VisitScalar(const Feature& f, ScalarType type, void* v) override {
    std::string path;
    const bson_iter_t it = Next(f, &path);
    if (type == ScalarType::kBool) {
      if (!BSON_ITER_HOLDS_BOOL(&it)) WrongType(it, path, "bool");
      *static_cast<bool*>(v) = bson_iter_bool(&it);
      return;
    }
    if (type == ScalarType::kFloat32 || type == ScalarType::kFloat64) {
      const double x = ReadNumber(it, path);
      if (type == ScalarType::kFloat32) {
        *static_cast<float*>(v) = static_cast<float>(x);
      } else {
        *static_cast<double*>(v) = x;
      }
      return;
    }
    const std::int64_t x = ReadInteger(it, path);
    auto store = [&](auto* out) {
      using T = std::remove_pointer_t<decltype(out)>;
      if constexpr (std::is_same_v<T, std::uint64_t>) {
        *out = static_cast<std::uint64_t>(x);
      } else {
        if (x < static_cast<std::int64_t>(std::numeric_limits<T>::min()) ||
            x > static_cast<std::int64_t>(std::numeric_limits<T>::max())) {
          throw TypeError(path + ": " + std::to_string(x) + " is out of range for " +
                          std::string(ScalarTypeName(type)));
        }
        *out = static_cast<T>(x);
      }
    };
    switch (type) {
      case ScalarType::kInt8: store(static_cast<std::int8_t*>(v)); break;
      case ScalarType::kUInt8: store(static_cast<std::uint8_t*>(v)); break;
      case ScalarType::kInt16: store(static_cast<std::int16_t*>(v)); break;
      case ScalarType::kUInt16: store(static_cast<std::uint16_t*>(v)); break;
      case ScalarType::kInt32: store(static_cast<std::int32_t*>(v)); break;
      case ScalarType::kUInt32: store(static_cast<std::uint32_t*>(v)); break;
      case ScalarType::kInt64: store(static_cast<std::int64_t*>(v)); break;
      case ScalarType::kUInt64: store(static_cast<std::uint64_t*>(v)); break;
      default: break;
    }
  }

  void VisitString(const Feature& f, std::string& value) override {
    std::string path;
    value = ReadString(Next(f, &path), path);
  }

  void VisitEnum(const Feature& f, int& index, const std::vector<std::string_view>& names) override {
    std::string path;
    const std::string name = ReadString(Next(f, &path), path);
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (names[i] == name) {
        index = static_cast<int>(i);
        return;
      }
    }
    std::string list;
    for (auto n : names) list += (list.empty() ? "" : ", ") + std::string(n);
    throw TypeError(path + ": '" + name + "' is not one of " + list);
  }

  void VisitMatrix(const Feature& f, const MatrixRef& m) override {
    std::string path;
    const bson_iter_t it = Next(f, &path);
    bson_iter_t child = Recurse(it, true, path);
    const int n = m.rows * m.cols;
    int i = 0;
    while (bson_iter_next(&child)) {
      if (i >= n) break;
      const std::string element = path + "[" + std::to_string(i) + "]";
      if (m.scalar == ScalarType::kInt32) {
        const std::int64_t x = ReadInteger(child, element);
        if (x < std::numeric_limits<std::int32_t>::min() || x > std::numeric_limits<std::int32_t>::max()) {
          throw TypeError(element + ": out of range for int32");
        }
        static_cast<std::int32_t*>(m.data)[i] = static_cast<std::int32_t>(x);
      } else if (m.scalar == ScalarType::kFloat32) {
        static_cast<float*>(m.data)[i] = static_cast<float>(ReadNumber(child, element));
      } else {
        static_cast<double*>(m.data)[i] = ReadNumber(child, element);
      }
      ++i;
    }
    int count = i;
    while (bson_iter_next(&child)) ++count;
    if (count != n) {
      throw TypeError(path + ": expected " + std::to_string(m.rows) + "×" + std::to_string(m.cols) + " = " +
                      std::to_string(n) + " numbers, found " + std::to_string(count));
    }
  }

  void VisitArray(const Feature& f, ArrayAccess& array) override {
    std::string path;
    const bson_iter_t it = Next(f, &path);
    bson_iter_t child = Recurse(it, true, path);
    std::size_t n = 0;
    for (bson_iter_t count = child; bson_iter_next(&count);) ++n;
    array.resize(n);
    stack_.push_back({child, true, path, {}});
    for (std::size_t i = 0; i < n; ++i) array.VisitElement(i, *this, f);
    stack_.pop_back();
  }

  void VisitNumericArray(const Feature& f, NumericArray& a) override {
    std::string path;
    const Blob blob = ReadBlob(Next(f, &path), path);
    if (blob.encoding != "raw") throw TypeError(path + ": encoding '" + blob.encoding + "' is not raw");
    a.Assign(blob.dtype, blob.shape, std::vector<std::uint8_t>(blob.data, blob.data + blob.size));
  }

  void VisitStruct(const Feature& f, StructAccess& value) override {
    std::string path;
    const bson_iter_t it = Next(f, &path);
    stack_.push_back({Recurse(it, false, path), false, path, {}});
    value.Accept(*this);
    CheckExtra(stack_.back());
    stack_.pop_back();
  }

  void VisitReference(const Feature& f, FsRef& ref) override {
    std::string path;
    const std::int64_t id = ReadInteger(Next(f, &path), path);
    if (id < 0) throw TypeError(path + ": a reference is a non-negative annotation id");
    ref.id = static_cast<std::uint64_t>(id);
  }

 private:
  struct Frame {
    bson_iter_t iter;  // documents: positioned before the first field; arrays: advanced per element
    bool array;
    std::string path;
    std::set<std::string> seen;
    std::uint32_t next = 0;
  };

  bson_iter_t Next(const Feature& f, std::string* path) {
    Frame& top = stack_.back();
    if (top.array) {
      *path = top.path + "[" + std::to_string(top.next++) + "]";
      if (!bson_iter_next(&top.iter)) throw TypeError(*path + ": missing array element");
      return top.iter;
    }
    *path = Join(top.path, f.name);
    bson_iter_t it = top.iter;
    if (!bson_iter_find_w_len(&it, f.name.data(), static_cast<int>(f.name.size()))) {
      throw TypeError(*path + ": missing");
    }
    top.seen.insert(std::string(f.name));
    return it;
  }

  static void CheckExtra(const Frame& frame) {
    bson_iter_t it = frame.iter;
    while (bson_iter_next(&it)) {
      const std::string key(bson_iter_key(&it), bson_iter_key_len(&it));
      if (!frame.seen.count(key)) throw TypeError(Join(frame.path, key) + ": not a feature of this type");
    }
  }

  std::vector<Frame> stack_;
};

}  // namespace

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

void WriteFeatures(bson_t* doc, FeatureStructure& value) {
  BsonWriter writer(doc);
  value.Accept(writer);
}

void ReadFeatures(const bson_iter_t& doc, FeatureStructure& value, const std::string& path) {
  BsonReader reader(doc, path);
  value.Accept(reader);
  reader.CheckNoExtraFields();
}

std::int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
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
  if (!FindField(doc, key, &it)) throw TypeError(Join(path, key) + ": missing");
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
