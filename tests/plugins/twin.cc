// Built twice (twin_a, twin_b): two plugins registering the same name.
#include "percas/annotator/annotator_spec.h"
#include "percas/plugin.h"

namespace {
class Twin final : public percas::Annotator {
 public:
  static void Declare(percas::AnnotatorSpec<Twin>& spec) { spec.Doc("Does nothing."); }
  percas::Status Process(percas::Cas&) override { return percas::Status::Ok(); }
};
}  // namespace

PERCAS_REGISTER_ANNOTATOR(Twin, "Twin");
