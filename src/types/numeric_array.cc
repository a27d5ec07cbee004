#include "percas/types/numeric_array.h"

#include <string>

namespace percas {
namespace {

std::size_t ElementCount(const std::vector<std::int64_t>& shape) {
  std::size_t count = 1;
  for (auto d : shape) {
    if (d < 0) throw TypeError("NumericArray: negative dimension " + std::to_string(d));
    count *= static_cast<std::size_t>(d);
  }
  return shape.empty() ? 0 : count;
}

}  // namespace

NumericArray::NumericArray(ScalarType dtype, std::vector<std::int64_t> shape)
    : dtype_(dtype), shape_(std::move(shape)) {
  bytes_.resize(ElementCount(shape_) * ScalarTypeSize(dtype_));
}

std::size_t NumericArray::element_count() const noexcept {
  return bytes_.size() / ScalarTypeSize(dtype_);
}

void NumericArray::Assign(ScalarType dtype, std::vector<std::int64_t> shape,
                          std::vector<std::uint8_t> bytes) {
  const std::size_t expected = ElementCount(shape) * ScalarTypeSize(dtype);
  if (bytes.size() != expected) {
    throw TypeError("NumericArray: " + std::to_string(bytes.size()) + " bytes given but dtype " +
                    std::string(ScalarTypeName(dtype)) + " and the shape need " +
                    std::to_string(expected));
  }
  dtype_ = dtype;
  shape_ = std::move(shape);
  bytes_ = std::move(bytes);
}

void NumericArray::CheckDtype(ScalarType requested) const {
  if (requested != dtype_) {
    throw TypeError("NumericArray holds " + std::string(ScalarTypeName(dtype_)) + ", not " +
                    std::string(ScalarTypeName(requested)));
  }
}

}  // namespace percas
