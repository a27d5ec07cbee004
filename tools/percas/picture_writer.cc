#include "picture_writer.h"

#include <pthread.h>
#include <sched.h>

#include "percas/error.h"
#include "percas/io/image_io.h"

namespace percas::cli {

PictureWriter::PictureWriter(std::function<void(const std::string&)> report, std::size_t depth)
    : report_(std::move(report)), depth_(std::max<std::size_t>(depth, 1)), thread_([this] { Loop(); }) {}

PictureWriter::~PictureWriter() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  changed_.notify_all();
  thread_.join();
}

void PictureWriter::Write(std::string path, Image picture) {
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [&] { return queue_.size() < depth_; });
  queue_.emplace_back(std::move(path), std::move(picture));
  changed_.notify_all();
}

std::size_t PictureWriter::Finish() {
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [&] { return queue_.empty() && !writing_; });
  return failed_;
}

void PictureWriter::Loop() {
#ifdef __linux__
  // Encoding takes the CPU the frame loop leaves idle, not the loop's own:
  // SCHED_IDLE needs no privilege. When the loop keeps every core busy the
  // queue fills and Write() waits, so no picture is ever dropped.
  sched_param idle{};
  pthread_setschedparam(pthread_self(), SCHED_IDLE, &idle);
#endif
  std::unique_lock lock(mutex_);
  for (;;) {
    changed_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
    if (queue_.empty()) return;  // stopping, nothing left
    auto [path, picture] = std::move(queue_.front());
    queue_.pop_front();
    writing_ = true;
    changed_.notify_all();
    lock.unlock();
    std::string error;
    try {
      WriteImage(path, picture);
    } catch (const std::exception& e) {
      error = e.what();
    }
    lock.lock();
    writing_ = false;
    if (!error.empty()) {
      ++failed_;
      lock.unlock();
      report_(error);
      lock.lock();
    }
    changed_.notify_all();
  }
}

}  // namespace percas::cli
