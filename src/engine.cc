#include "percas/engine.h"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <future>
#include <iostream>

#include "annotator/contract_check.h"
#include "percas/error.h"

namespace percas {
namespace {

using Clock = std::chrono::steady_clock;

double MillisecondsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

std::string StepLabel(const StepConfig& step) {
  return "step '" + step.name + "' (" + step.annotator + ")";
}

std::string FrameLabel(const Cas& cas) {
  return "frame " + std::to_string(cas.frame_index()) +
         (cas.source().empty() ? std::string() : " (" + cas.source() + ")");
}

bool CheckContractsByDefault() {
#ifndef NDEBUG
  return true;
#else
  const char* env = std::getenv("PERCAS_CHECK_CONTRACTS");
  return env && std::string(env) == "1";
#endif
}

}  // namespace

Engine::Engine(PipelineConfig config, const Registry& registry, const Services& services)
    : config_(std::move(config)), check_contracts_(CheckContractsByDefault()) {
  Services offered = services;
  offered.attributes.clear();
  for (const auto& step_config : config_.steps) {
    for (const auto& a : registry.GetAnnotator(step_config.annotator).description.contract.attributes) {
      offered.attributes.push_back(ParseAttributeSource(a.key, a.feature, a.numeric));
    }
  }
  for (const auto& step_config : config_.steps) {
    if (step_config.async) continue;  // a worker's (docs/workers.md)
    const auto& factory = registry.GetAnnotator(step_config.annotator);
    std::string error;
    auto instance = factory.create(step_config.params, &error);
    if (!instance) {
      Close();
      throw Error(config_.file + ": " + StepLabel(step_config) + ": " + error);
    }
    steps_.push_back(Step{step_config, std::move(instance), factory.description.contract});
    const Status opened = steps_.back().instance->Open(GrantedServices(factory.description.contract, offered));
    if (!opened.ok()) {
      Close();
      throw Error(config_.file + ": " + StepLabel(step_config) + " failed to open: " +
                  opened.message());
    }
  }
}

Engine::~Engine() {
  if (closed_) return;
  for (const auto& failure : Close()) std::cerr << "percas: " << failure.message << "\n";
}

std::vector<StepFailure> Engine::Close() {
  std::vector<StepFailure> failures;
  if (closed_) return failures;
  closed_ = true;
  for (auto it = steps_.rbegin(); it != steps_.rend(); ++it) {
    const Status closed = it->instance->Close();
    if (!closed.ok()) {
      failures.push_back({it->config.name, StepLabel(it->config) + ": " + closed.message()});
    }
  }
  return failures;
}

FrameResult Engine::Process(Cas& cas) {
  if (closed_) throw Error("Engine::Process called after Close");
  FrameResult result;
  const auto frame_start = Clock::now();
  for (auto& step : steps_) {
    cas.set_producer(step.config.name);
    const detail::StepOutputs before = check_contracts_ ? detail::OutputsOf(cas) : detail::StepOutputs{};
    detail::ReadRecorder reads(step.contract);
    const auto start = Clock::now();
    Status status = Status::Ok();
    {
      const detail::ScopedReadCheck watching(check_contracts_ ? &reads : nullptr);
      status = step.instance->Process(cas);
    }
    result.timings.push_back({step.config.name, MillisecondsSince(start)});
    if (check_contracts_) {
      const std::string broke = detail::ContractBreach(cas, step.config.name, step.contract, before, reads);
      if (!broke.empty()) {
        result.failures.push_back({step.config.name, StepLabel(step.config) + " broke its contract on " +
                                                         FrameLabel(cas) + ": " + broke +
                                                         ", which its contract does not declare"});
      }
    }
    if (status.code() == Status::Code::kDropFrame) {
      result.dropped = true;
      result.dropped_by = step.config.name;
      result.drop_reason = status.message();
      break;
    }
    if (status.code() == Status::Code::kError) {
      result.failures.push_back({step.config.name, StepLabel(step.config) + " failed on " +
                                                       FrameLabel(cas) + ": " + status.message()});
      if (step.config.on_error == OnError::kStop) {
        result.stop = true;
        break;
      }
      if (step.config.on_error == OnError::kDropFrame) {
        result.dropped = true;
        result.dropped_by = step.config.name;
        result.drop_reason = status.message();
        break;
      }
    }
  }
  cas.set_producer({});
  result.total_ms = MillisecondsSince(frame_start);
  return result;
}

RunSummary RunPipeline(Engine& engine, const FrameSource& source, const RunOptions& options,
                       const FrameCallback& on_frame, const ReadErrorCallback& on_read_error) {
  RunSummary summary;
  summary.frames_total = source.size();
  if (options.limit > 0 && options.limit < summary.frames_total) summary.frames_total = options.limit;

  // Decoding runs one frame ahead on another thread. Exceptions travel
  // through the future and are reported for the frame they belong to.
  auto read = [&source](std::size_t index) {
    Cas cas = source.Read(index);
    cas.set_frame_index(index);
    return cas;
  };
  std::future<Cas> next;
  if (summary.frames_total > 0) next = std::async(std::launch::async, read, 0);
  for (std::size_t i = 0; i < summary.frames_total; ++i) {
    Cas cas;
    bool read_ok = true;
    std::string read_error;
    try {
      cas = next.get();
    } catch (const std::exception& e) {
      read_ok = false;
      read_error = e.what();
    }
    if (i + 1 < summary.frames_total) next = std::async(std::launch::async, read, i + 1);

    if (!read_ok) {
      ++summary.read_errors;
      if (on_read_error) on_read_error(i, read_error);
      if (options.stop_on_read_error) {
        summary.stopped = true;
        summary.stop_reason = read_error;
        break;
      }
      continue;
    }
    const FrameResult result = engine.Process(cas);
    ++summary.frames_processed;
    if (result.dropped) ++summary.frames_dropped;
    summary.step_failures += result.failures.size();
    if (on_frame) on_frame(cas, result);
    if (result.stop) {
      summary.stopped = true;
      summary.stop_reason = result.failures.empty() ? "stopped" : result.failures.back().message;
      break;
    }
  }
  if (next.valid()) next.wait();  // never leave a reader thread behind
  return summary;
}

}  // namespace percas
