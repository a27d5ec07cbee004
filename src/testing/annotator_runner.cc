#include "percas/testing/annotator_runner.h"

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
  const auto& factory = registry_->GetAnnotator(annotator);
  const auto params = ParseParams(factory.description, params_yaml, "params of " + annotator);
  std::string error;
  instance_ = factory.create(params, &error);
  if (!instance_) throw Error(annotator + ": " + error);
  name_ = annotator;
}

AnnotatorRunner::~AnnotatorRunner() {
  if (opened_) instance_->Close();
}

Status AnnotatorRunner::Process(Cas& cas) {
  if (!opened_) {
    const Status opened = instance_->Open();
    if (!opened.ok()) return opened;
    opened_ = true;
  }
  cas.set_producer(name_);
  return instance_->Process(cas);
}

}  // namespace percas::testing
