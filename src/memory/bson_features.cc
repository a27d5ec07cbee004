#include "bson_features.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <limits>
#include <set>

#include "percas/error.h"

namespace percas::bson_detail {

namespace {

// ---------------------------------------------------------------- writer

class BsonWriter final : public FeatureVisitor {
 public:
  explicit BsonWriter(bson_t* root) { stack_.push_back({root, false, 0, ""}); }

  void VisitScalar(const Feature& f, ScalarType type, void* v) override {
    const Key k = NextKey(f);
    bson_t* d = stack_.back().doc;
    DispatchScalarType(type, [&](auto tag) {
      using T = typename decltype(tag)::type;
      const T x = *static_cast<const T*>(v);
      if constexpr (std::is_same_v<T, bool>) {
        bson_append_bool(d, k.data(), k.len(), x);
      } else if constexpr (std::is_floating_point_v<T>) {
        bson_append_double(d, k.data(), k.len(), x);
      } else if constexpr (sizeof(T) < 4 || std::is_same_v<T, std::int32_t>) {
        bson_append_int32(d, k.data(), k.len(), x);
      } else {
        // uint32 widens to int64; uint64 is stored two's complement, so values
        // above INT64_MAX come back bit-exact.
        bson_append_int64(d, k.data(), k.len(), static_cast<std::int64_t>(x));
      }
    });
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
    return {std::string(f.name), JoinPath(top.path, f.name)};
  }

  std::vector<Frame> stack_;
  struct Child {
    bson_t doc;
  };
  std::vector<std::unique_ptr<Child>> children_;  // open sub-documents, at stable addresses
};

// ---------------------------------------------------------------- reader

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
    DispatchScalarType(type, [&](auto tag) {
      using T = typename decltype(tag)::type;
      if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) store(static_cast<T*>(v));
    });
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

  bool Holds(const Feature& f) override {
    const Frame& top = stack_.back();
    if (top.array) return true;
    bson_iter_t it = top.iter;
    return bson_iter_find_w_len(&it, f.name.data(), static_cast<int>(f.name.size()));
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
    *path = JoinPath(top.path, f.name);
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
      if (!frame.seen.count(key)) throw TypeError(JoinPath(frame.path, key) + ": not a feature of this type");
    }
  }

  std::vector<Frame> stack_;
};

}  // namespace

void WriteFeatures(bson_t* doc, StructAccess& value) {
  BsonWriter writer(doc);
  value.Accept(writer);
}

void ReadFeatures(const bson_iter_t& doc, StructAccess& value, const std::string& path, OtherFields others) {
  BsonReader reader(doc, path);
  value.Accept(reader);
  if (others == OtherFields::kRefused) reader.CheckNoExtraFields();
}

}  // namespace percas::bson_detail
