#pragma once

#include <memory>
#include <string_view>

#include "percas/cas/view.h"
#include "percas/types/feature_visitor.h"

namespace percas {

// An annotation value: an instance of a registered type. Types derive from
// FeatureStructureOf<Self> and declare, once,
//   static constexpr std::string_view kTypeName = "percas.Plane";
//   static constexpr int kTypeVersion = 1;
//   static constexpr std::string_view kTypeDoc = "...";
//   void Serialize(FeatureVisitor& v) { v("name", member, "doc"); ... }
class FeatureStructure : public StructAccess {
 public:
  std::string_view struct_name() const final { return type_name(); }
  virtual std::string_view type_name() const = 0;
  virtual int type_version() const = 0;
  virtual std::unique_ptr<FeatureStructure> Clone() const = 0;
};

template <class Derived>
class FeatureStructureOf : public FeatureStructure {
 public:
  std::string_view type_name() const final { return Derived::kTypeName; }
  int type_version() const final { return Derived::kTypeVersion; }
  void Accept(FeatureVisitor& visitor) final { static_cast<Derived*>(this)->Serialize(visitor); }
  std::unique_ptr<FeatureStructure> Clone() const final {
    return std::make_unique<Derived>(static_cast<const Derived&>(*this));
  }
};

namespace detail {

// Told of every typed read (FeatureAs, and so Select, Find and
// FindAnnotation) and every view access through the Cas (color(), cloud(),
// hypotheses(), HasView, ...) on the thread that set it: the engine and the
// test harness set one around a step while they check contracts
// (Engine::check_contracts).
class TypedReadObserver {
 public:
  virtual void OnTypedRead(std::string_view type_name) noexcept = 0;
  virtual void OnViewRead(View view) noexcept = 0;

 protected:
  ~TypedReadObserver() = default;
};
// This thread's observer (null: none). Lives in libpercas, so plugins share it.
TypedReadObserver*& CurrentTypedReadObserver() noexcept;

}  // namespace detail

// `value` as a T when it is one: same registered name *and* same type
// version, else nullptr. typeid differs across plugin objects, so names
// decide; the version keeps a structure of another layout (one a memory
// kept opaque, or one a plugin built against an older header made) from
// being read as T.
template <class T>
const T* FeatureAs(const FeatureStructure& value) noexcept {
  if (auto* observer = detail::CurrentTypedReadObserver()) observer->OnTypedRead(T::kTypeName);
  if (value.type_name() != T::kTypeName || value.type_version() != T::kTypeVersion) return nullptr;
  return static_cast<const T*>(&value);
}

}  // namespace percas
