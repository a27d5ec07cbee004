#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "percas/types/enum_names.h"
#include "percas/types/feature_ref.h"
#include "percas/types/numeric_array.h"
#include "percas/types/scalar_type.h"

namespace percas {

class FeatureVisitor;

// Name and documentation of one feature, as declared in a type's Serialize.
struct Feature {
  std::string_view name;
  std::string_view doc;
  // The type version that added it (0: there from the first). Documents
  // stored before lack it; readers then leave the value as constructed.
  int since_version = 0;
};

// A fixed-size matrix or vector feature (Eigen, column-major).
struct MatrixRef {
  ScalarType scalar;
  int rows;
  int cols;
  void* data;
};

// A structure that can be visited: a registered FeatureStructure or a plain
// nested struct with a Serialize(FeatureVisitor&) member.
class StructAccess {
 public:
  virtual ~StructAccess() = default;
  virtual std::string_view struct_name() const = 0;
  virtual void Accept(FeatureVisitor& visitor) = 0;
};

// A variable-length array feature (std::vector of any feature kind).
// Visitors resize it and visit element by element, which lets one visitor
// implementation serve arrays of scalars, matrices, strings and structs.
class ArrayAccess {
 public:
  virtual ~ArrayAccess() = default;
  virtual std::size_t size() const = 0;
  virtual void resize(std::size_t n) = 0;
  virtual void VisitElement(std::size_t index, FeatureVisitor& visitor, const Feature& feature) = 0;
};

// The one interface through which every generic operation on feature
// structures works: JSON and BSON writers and readers, the type catalogue,
// equality checks. A type declares its features once, in Serialize:
//
//   void Serialize(FeatureVisitor& v) {
//     v("coefficients", coefficients, "ax + by + cz + d = 0, unit normal");
//     v("inliers", inliers, "points on the plane");
//   }
//
// Visitors may read or write the referenced values.
class FeatureVisitor {
 public:
  virtual ~FeatureVisitor() = default;

  virtual void VisitScalar(const Feature& feature, ScalarType type, void* value) = 0;
  virtual void VisitString(const Feature& feature, std::string& value) = 0;
  virtual void VisitEnum(const Feature& feature, int& index,
                         const std::vector<std::string_view>& names) = 0;
  virtual void VisitMatrix(const Feature& feature, const MatrixRef& matrix) = 0;
  virtual void VisitArray(const Feature& feature, ArrayAccess& array) = 0;
  virtual void VisitNumericArray(const Feature& feature, NumericArray& array) = 0;
  virtual void VisitStruct(const Feature& feature, StructAccess& value) = 0;
  virtual void VisitReference(const Feature& feature, FsRef& ref) = 0;

  template <class T>
  void operator()(std::string_view name, T& value, std::string_view doc = {});

  // A feature added to a stored type in `version` (its kTypeVersion then):
  // documents written before lack it and read back with the value as the
  // type constructs it, so a memory of older documents still opens.
  template <class T>
  void Added(int version, std::string_view name, T& value, std::string_view doc = {});

 protected:
  // Whether the source a reader reads holds the feature; writers and
  // describers visit every feature.
  virtual bool Holds(const Feature&) { return true; }

 private:
  template <class T>
  void Visit(const Feature& feature, T& value);
};

namespace detail {

template <class T>
struct IsFixedEigen : std::false_type {};
template <class S, int R, int C, int O, int MR, int MC>
struct IsFixedEigen<Eigen::Matrix<S, R, C, O, MR, MC>>
    : std::bool_constant<(R > 0 && C > 0 && !(O & Eigen::RowMajor) &&
                          (std::is_same_v<S, float> || std::is_same_v<S, double> ||
                           std::is_same_v<S, std::int32_t>))> {};

template <class T>
struct IsVector : std::false_type {};
template <class E, class A>
struct IsVector<std::vector<E, A>> : std::true_type {};

template <class T>
concept SerializableStruct = requires(T t, FeatureVisitor& v) { t.Serialize(v); };

template <class T>
class StructRef final : public StructAccess {
 public:
  explicit StructRef(T& value) : value_(value) {}
  std::string_view struct_name() const override {
    if constexpr (requires { T::kTypeName; }) {
      return T::kTypeName;
    } else {
      return "struct";
    }
  }
  void Accept(FeatureVisitor& visitor) override { value_.Serialize(visitor); }

 private:
  T& value_;
};

template <class Vec>
class VectorRef final : public ArrayAccess {
 public:
  explicit VectorRef(Vec& values) : values_(values) {}
  std::size_t size() const override { return values_.size(); }
  void resize(std::size_t n) override { values_.resize(n); }
  void VisitElement(std::size_t index, FeatureVisitor& visitor, const Feature& feature) override {
    if constexpr (std::is_same_v<typename Vec::value_type, bool>) {
      // std::vector<bool> has no addressable elements.
      bool element = values_[index];
      visitor(feature.name, element, feature.doc);
      values_[index] = element;
    } else {
      visitor(feature.name, values_[index], feature.doc);
    }
  }

 private:
  Vec& values_;
};

}  // namespace detail

template <class T>
void FeatureVisitor::operator()(std::string_view name, T& value, std::string_view doc) {
  Visit(Feature{name, doc}, value);
}

template <class T>
void FeatureVisitor::Added(int version, std::string_view name, T& value, std::string_view doc) {
  const Feature feature{name, doc, version};
  if (Holds(feature)) Visit(feature, value);
}

template <class T>
void FeatureVisitor::Visit(const Feature& feature, T& value) {
  if constexpr (kIsScalarFeature<T>) {
    VisitScalar(feature, ScalarTypeOf<T>(), &value);
  } else if constexpr (std::is_same_v<T, std::string>) {
    VisitString(feature, value);
  } else if constexpr (NamedEnum<T>) {
    int index = static_cast<int>(value);
    VisitEnum(feature, index, PercasEnumNames(T{}));
    value = static_cast<T>(index);
  } else if constexpr (detail::IsFixedEigen<T>::value) {
    VisitMatrix(feature, MatrixRef{ScalarTypeOf<typename T::Scalar>(),
                                   static_cast<int>(T::RowsAtCompileTime),
                                   static_cast<int>(T::ColsAtCompileTime), value.data()});
  } else if constexpr (detail::IsVector<T>::value) {
    detail::VectorRef<T> array(value);
    VisitArray(feature, array);
  } else if constexpr (std::is_same_v<T, NumericArray>) {
    VisitNumericArray(feature, value);
  } else if constexpr (std::is_same_v<T, FsRef>) {
    VisitReference(feature, value);
  } else if constexpr (detail::SerializableStruct<T>) {
    detail::StructRef<T> nested(value);
    VisitStruct(feature, nested);
  } else {
    static_assert(sizeof(T) == 0,
                  "unsupported feature type: use a scalar, std::string, a named enum, a fixed "
                  "Eigen matrix, std::vector, NumericArray, FsRef or a struct with Serialize");
  }
}

}  // namespace percas
