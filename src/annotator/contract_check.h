#pragma once

#include <string>

#include "percas/annotator/contract.h"
#include "percas/cas/cas.h"
#include "percas/types/feature_structure.h"

namespace percas::detail {

// What a step could change that its contract must declare.
struct StepOutputs {
  std::size_t hypotheses = 0;
  bool normals = false;
  bool color_labels = false;
};

StepOutputs OutputsOf(const Cas& cas);

// The first thing the step named `step` wrote (annotations it produced,
// hypotheses, the normals or colour-label views) that `contract` does not
// declare; empty when it kept to it. Reads are ReadRecorder's.
std::string UndeclaredWrite(const Cas& cas, const std::string& step, const Contract& contract,
                            const StepOutputs& before);

// Notes the first annotation type a step reads (through FeatureAs), and the
// first view it touches through the Cas, that its contract declares neither
// as read, optional read nor write.
class ReadRecorder final : public TypedReadObserver {
 public:
  explicit ReadRecorder(const Contract& contract) : contract_(contract) {}
  void OnTypedRead(std::string_view type_name) noexcept override;
  void OnViewRead(View view) noexcept override;
  // "percas.Plane" or "the color view"; empty while every read was declared.
  const std::string& first_undeclared() const noexcept { return first_undeclared_; }

 private:
  template <class Describe>
  void Note(const Describe& what) noexcept;  // first_undeclared_ = what(), unless that throws
  const Contract& contract_;
  std::string first_undeclared_;
};

// How the step named `step` broke `contract`, for the engine's and the test
// harness's messages: "it wrote X" (checked first) or "it read Y"; empty
// when it kept to it.
std::string ContractBreach(const Cas& cas, const std::string& step, const Contract& contract,
                           const StepOutputs& before, const ReadRecorder& reads);

// Installs a recorder as this thread's observer for its scope (null: none).
class ScopedReadCheck {
 public:
  explicit ScopedReadCheck(ReadRecorder* recorder) noexcept;
  ~ScopedReadCheck();
  ScopedReadCheck(const ScopedReadCheck&) = delete;
  ScopedReadCheck& operator=(const ScopedReadCheck&) = delete;

 private:
  TypedReadObserver* previous_;
};

}  // namespace percas::detail
