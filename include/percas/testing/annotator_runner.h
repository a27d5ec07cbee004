#pragma once

#include <memory>
#include <string>
#include <vector>

#include "percas/annotator/status.h"
#include "percas/cas/cas.h"
#include "percas/registry.h"

namespace percas::testing {

// Runs one annotator by its registered name on CASes built in a test, with
// parameters given as YAML and checked exactly as in a pipeline:
//
//   AnnotatorRunner runner("PointCounter", "{min_depth: 0.5}");
//   Cas cas = ...;
//   ASSERT_TRUE(runner.Process(cas).ok());
//
// Plugins come from the default search path (PERCAS_PLUGIN_PATH, then the
// directory beside libpercas) unless a registry is given.
class AnnotatorRunner {
 public:
  explicit AnnotatorRunner(const std::string& annotator, const std::string& params_yaml = "{}");
  AnnotatorRunner(const Registry& registry, const std::string& annotator,
                  const std::string& params_yaml = "{}");
  ~AnnotatorRunner();

  // Services lent to the annotator (as far as its contract declares them);
  // set before the first Process.
  void set_services(const Services& services) { services_ = services; }
  // Opens the annotator on first use; sets the CAS's producer to its name.
  Status Process(Cas& cas);
  const Registry& registry() const noexcept { return *registry_; }

 private:
  void Init(const std::string& annotator, const std::string& params_yaml);
  std::unique_ptr<Registry> owned_registry_;
  const Registry* registry_ = nullptr;
  std::string name_;
  const AnnotatorFactory* factory_ = nullptr;  // looked up once
  std::unique_ptr<AnnotatorInstance> instance_;
  bool opened_ = false;
  Services services_;
};

}  // namespace percas::testing
