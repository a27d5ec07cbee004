#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "percas/annotator/annotator_instance.h"
#include "percas/io/frame_source.h"
#include "percas/pipeline/pipeline_config.h"
#include "percas/registry.h"
#include "percas/step_timing.h"

namespace percas {

struct StepFailure {
  std::string step;
  std::string message;  // "step 'counter' (PointCounter) failed on frame 3 (x.pcd): ..."
};

// What happened to one frame.
struct FrameResult {
  bool dropped = false;
  std::string dropped_by;   // step that dropped it
  std::string drop_reason;
  bool stop = false;        // a step with on_error: stop failed
  double total_ms = 0;
  std::vector<StepTiming> timings;  // steps that ran, in order
  std::vector<StepFailure> failures;
};

// Runs a validated pipeline's steps on frames. Construction creates and
// opens every annotator (throws Error naming the step when one cannot);
// Close (or destruction) closes them.
class Engine {
 public:
  // `services` are lent to the steps that declare them (Contract::services).
  Engine(PipelineConfig config, const Registry& registry, const Services& services = {});
  ~Engine();
  Engine(const Engine&) = delete;
  Engine& operator=(const Engine&) = delete;

  FrameResult Process(Cas& cas);
  // Returns close failures (also logged at destruction when not called).
  std::vector<StepFailure> Close();
  const PipelineConfig& config() const noexcept { return config_; }
  // After each step, checks that it wrote only what its contract declares
  // (annotation types, hypotheses, normals, colour labels) and read only
  // declared annotation types (FeatureAs on the step's thread), and reports
  // a failure naming the undeclared write or read. On by default in debug builds and
  // when PERCAS_CHECK_CONTRACTS=1 (the tests set it).
  void set_check_contracts(bool on) noexcept { check_contracts_ = on; }
  bool check_contracts() const noexcept { return check_contracts_; }

 private:
  struct Step {
    StepConfig config;
    std::unique_ptr<AnnotatorInstance> instance;
    Contract contract;
  };
  PipelineConfig config_;
  std::vector<Step> steps_;
  bool closed_ = false;
  bool check_contracts_ = false;
};

struct RunOptions {
  std::size_t limit = 0;  // 0 = all frames
  bool stop_on_read_error = false;
};

struct RunSummary {
  std::size_t frames_total = 0;
  std::size_t frames_processed = 0;
  std::size_t frames_dropped = 0;
  std::size_t read_errors = 0;
  std::size_t step_failures = 0;
  bool stopped = false;
  std::string stop_reason;
};

using FrameCallback = std::function<void(const Cas& cas, const FrameResult& result)>;
using ReadErrorCallback = std::function<void(std::size_t index, const std::string& message)>;

// Reads frames in order, decoding frame i+1 on a second thread while frame i
// is processed. A frame that cannot be read is reported and skipped unless
// options say stop.
RunSummary RunPipeline(Engine& engine, const FrameSource& source, const RunOptions& options,
                       const FrameCallback& on_frame, const ReadErrorCallback& on_read_error);

}  // namespace percas
