#include "percas/testing/annotator_runner.h"

#include "annotator/contract_check.h"
#include "percas/error.h"
#include "percas/pipeline/pipeline_loader.h"

namespace percas::testing {

AnnotatorRunner::AnnotatorRunner(const std::string& annotator, const std::string& params_yaml)
    : owned_registry_(std::make_unique<Registry>()) {
  owned_registry_->LoadDefaultPlugins();
  registry_ = owned_registry_.get();
  Init(annotator, params_yaml);
}

AnnotatorRunner::AnnotatorRunner(const Registry& registry, const std::string& annotator,
                                 const std::string& params_yaml)
    : registry_(&registry) {
  Init(annotator, params_yaml);
}

void AnnotatorRunner::Init(const std::string& annotator, const std::string& params_yaml) {
  factory_ = &registry_->GetAnnotator(annotator);
  const auto params = ParseParams(factory_->description, params_yaml, "params of " + annotator);
  std::string error;
  instance_ = factory_->create(params, &error);
  if (!instance_) throw Error(annotator + ": " + error);
  name_ = annotator;
}

AnnotatorRunner::~AnnotatorRunner() {
  if (opened_) instance_->Close();
}

Status AnnotatorRunner::Process(Cas& cas) {
  if (!opened_) {
    const Status opened = instance_->Open(GrantedServices(factory_->description.contract, services_));
    if (!opened.ok()) return opened;
    opened_ = true;
  }
  cas.set_producer(name_);
  // The harness holds every annotator to its contract, as the engine does in tests.
  const auto& contract = factory_->description.contract;
  const detail::StepOutputs before = detail::OutputsOf(cas);
  detail::ReadRecorder reads(contract);
  Status status = Status::Ok();
  {
    const detail::ScopedReadCheck watching(&reads);
    status = instance_->Process(cas);
  }
  const std::string broke = detail::ContractBreach(cas, name_, contract, before, reads);
  if (!broke.empty()) return Status::Error(name_ + " broke its contract: " + broke + ", which its contract does not declare");
  return status;
}

}  // namespace percas::testing
