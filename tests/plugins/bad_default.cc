// A plugin whose parameter default violates its own range.
#include "percas/annotator/annotator_spec.h"
#include "percas/plugin.h"

namespace {
class BadDefault final : public percas::Annotator {
 public:
  static void Declare(percas::AnnotatorSpec<BadDefault>& spec) {
    spec.Doc("Broken on purpose.");
    spec.Param("ratio", &BadDefault::ratio_, "a ratio").Range(0.0, 1.0);
  }
  percas::Status Process(percas::Cas&) override { return percas::Status::Ok(); }

 private:
  double ratio_ = 2.0;
};
}  // namespace

PERCAS_REGISTER_ANNOTATOR(BadDefault, "BadDefault");
