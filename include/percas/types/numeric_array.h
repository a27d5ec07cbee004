#pragma once

#include <cstdint>
#include <cstring>
#include <vector>

#include "percas/error.h"
#include "percas/types/scalar_type.h"

namespace percas {

// A large dense n-dimensional array (descriptors, histograms, masks) stored
// as raw bytes with its dtype and shape. Bytes are little-endian, row-major;
// serializers write dtype, shape and byte order beside the data.
class NumericArray {
 public:
  NumericArray() = default;
  NumericArray(ScalarType dtype, std::vector<std::int64_t> shape);

  template <class T>
  static NumericArray FromVector(const std::vector<T>& values, std::vector<std::int64_t> shape) {
    NumericArray array(ScalarTypeOf<T>(), std::move(shape));
    if (array.element_count() != values.size()) {
      throw TypeError("NumericArray: shape holds " + std::to_string(array.element_count()) +
                      " elements but " + std::to_string(values.size()) + " values were given");
    }
    if (!values.empty()) std::memcpy(array.bytes_.data(), values.data(), array.bytes_.size());
    return array;
  }

  ScalarType dtype() const noexcept { return dtype_; }
  const std::vector<std::int64_t>& shape() const noexcept { return shape_; }
  std::size_t element_count() const noexcept;
  const std::vector<std::uint8_t>& bytes() const noexcept { return bytes_; }
  std::vector<std::uint8_t>& mutable_bytes() noexcept { return bytes_; }

  // Typed view; throws TypeError when T is not the stored dtype.
  template <class T>
  const T* data() const {
    CheckDtype(ScalarTypeOf<T>());
    return reinterpret_cast<const T*>(bytes_.data());
  }
  template <class T>
  T* mutable_data() {
    CheckDtype(ScalarTypeOf<T>());
    return reinterpret_cast<T*>(bytes_.data());
  }

  // Replaces dtype, shape and bytes at once; throws TypeError when the byte
  // count does not match dtype and shape.
  void Assign(ScalarType dtype, std::vector<std::int64_t> shape, std::vector<std::uint8_t> bytes);

  bool operator==(const NumericArray& other) const = default;

 private:
  void CheckDtype(ScalarType requested) const;

  ScalarType dtype_ = ScalarType::kFloat32;
  std::vector<std::int64_t> shape_;
  std::vector<std::uint8_t> bytes_;
};

}  // namespace percas
