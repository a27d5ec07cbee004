#include "annotator/contract_check.h"

#include <algorithm>

namespace percas::detail {
namespace {

template <class T, class V>
bool Contains(const std::vector<T>& list, const V& value) {
  return std::find(list.begin(), list.end(), value) != list.end();
}

}  // namespace

StepOutputs OutputsOf(const Cas& cas) {
  StepOutputs f;
  f.hypotheses = cas.hypotheses().size();
  if (cas.cloud()) {
    f.normals = cas.cloud()->has_normals();
    f.color_labels = cas.cloud()->FindAttribute(kColorLabelAttribute) != nullptr;
  }
  return f;
}

std::string UndeclaredWrite(const Cas& cas, const std::string& step, const Contract& contract,
                            const StepOutputs& before) {
  const StepOutputs after = OutputsOf(cas);
  const auto writes_view = [&](View v) { return Contains(contract.writes_views, v); };
  if (after.hypotheses != before.hypotheses && !writes_view(View::kHypotheses)) return "hypotheses";
  if (after.normals && !before.normals && !writes_view(View::kNormals)) return "the normals view";
  if (after.color_labels && !before.color_labels && !writes_view(View::kColorLabels)) return "the color_labels view";
  const auto undeclared = [&](const Annotation& a) {
    return a.annotator == step && !Contains(contract.writes_types, std::string(a.value->type_name()));
  };
  for (const auto& a : cas.scene_annotations()) {
    if (undeclared(a)) return std::string(a.value->type_name());
  }
  for (const auto& h : cas.hypotheses()) {
    for (const auto& a : h.annotations()) {
      if (undeclared(a)) return std::string(a.value->type_name());
    }
  }
  return {};
}

TypedReadObserver*& CurrentTypedReadObserver() noexcept {
  thread_local TypedReadObserver* observer = nullptr;
  return observer;
}

template <class Describe>
void ReadRecorder::Note(const Describe& what) noexcept {
  try {
    first_undeclared_ = what();
  } catch (...) {  // out of memory while noting it: the check is lost, not the frame
  }
}

void ReadRecorder::OnTypedRead(std::string_view type_name) noexcept {
  if (!first_undeclared_.empty()) return;
  // A step may read what it writes itself (an earlier annotation of its own type).
  if (Contains(contract_.reads_types, type_name) || Contains(contract_.optional_types, type_name) ||
      Contains(contract_.writes_types, type_name)) {
    return;
  }
  Note([&] { return std::string(type_name); });
}

void ReadRecorder::OnViewRead(View view) noexcept {
  if (!first_undeclared_.empty()) return;
  if (Contains(contract_.reads_views, view) || Contains(contract_.optional_views, view) ||
      Contains(contract_.writes_views, view)) {
    return;
  }
  Note([&] { return "the " + std::string(EnumName(view)) + " view"; });
}

std::string ContractBreach(const Cas& cas, const std::string& step, const Contract& contract,
                           const StepOutputs& before, const ReadRecorder& reads) {
  const std::string wrote = UndeclaredWrite(cas, step, contract, before);
  if (!wrote.empty()) return "it wrote " + wrote;
  if (!reads.first_undeclared().empty()) return "it read " + reads.first_undeclared();
  return {};
}

ScopedReadCheck::ScopedReadCheck(ReadRecorder* recorder) noexcept
    : previous_(CurrentTypedReadObserver()) {
  CurrentTypedReadObserver() = recorder;
}

ScopedReadCheck::~ScopedReadCheck() { CurrentTypedReadObserver() = previous_; }

}  // namespace percas::detail
