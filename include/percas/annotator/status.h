#pragma once

#include <string>

namespace percas {

// What one call of open / process returned.
class Status {
 public:
  enum class Code {
    kOk,
    kDropFrame,  // the frame is not worth analysing further (blurred, empty): skip it cleanly
    kError,      // the step failed on this frame; the pipeline's on_error policy decides
  };

  static Status Ok() { return Status(Code::kOk, {}); }
  static Status DropFrame(std::string reason) { return Status(Code::kDropFrame, std::move(reason)); }
  static Status Error(std::string message) { return Status(Code::kError, std::move(message)); }

  Code code() const noexcept { return code_; }
  bool ok() const noexcept { return code_ == Code::kOk; }
  const std::string& message() const noexcept { return message_; }

 private:
  Status(Code code, std::string message) : code_(code), message_(std::move(message)) {}
  Code code_;
  std::string message_;
};

}  // namespace percas
