#pragma once

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <utility>

#include "percas/cas/image.h"

namespace percas::cli {

// Writes pictures on a thread of its own, so that PNG encoding (~7 ms a VGA
// frame) stays off the frame loop. At most `depth` pictures wait; Write()
// blocks beyond that, so a slow disk slows the run instead of growing memory.
// Failures go to `report` on the writing thread.
class PictureWriter {
 public:
  PictureWriter(std::function<void(const std::string&)> report, std::size_t depth = 4);
  ~PictureWriter();  // writes what is queued, then stops
  PictureWriter(const PictureWriter&) = delete;
  PictureWriter& operator=(const PictureWriter&) = delete;

  void Write(std::string path, Image picture);
  // Waits until everything queued is written; returns how many writes failed.
  std::size_t Finish();

 private:
  void Loop();

  std::function<void(const std::string&)> report_;
  std::size_t depth_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<std::pair<std::string, Image>> queue_;
  bool writing_ = false;
  bool stopping_ = false;
  std::size_t failed_ = 0;
  std::thread thread_;
};

}  // namespace percas::cli
