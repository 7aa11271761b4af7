#include "run/background_writer.h"

namespace ks {

BackgroundWriter::BackgroundWriter(int capacity)
    : capacity_(static_cast<std::size_t>(capacity < 1 ? 1 : capacity)), thread_([this] { run(); }) {}

BackgroundWriter::~BackgroundWriter() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  changed_.notify_all();
  thread_.join();
}

void BackgroundWriter::post(std::function<void()> task) {
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [&] { return tasks_.size() < capacity_ || failure_; });
  rethrow_locked();
  if (failure_) return;  // the run is ending on the error already reported
  tasks_.push_back(std::move(task));
  lock.unlock();
  changed_.notify_all();
}

void BackgroundWriter::check() {
  std::lock_guard lock(mutex_);
  rethrow_locked();
}

void BackgroundWriter::drain() {
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [&] { return (tasks_.empty() && !busy_) || failure_; });
  rethrow_locked();
}

// A failure is reported once: the caller that sees it ends the run, and later calls (from its cleanup)
// go on quietly.
void BackgroundWriter::rethrow_locked() {
  if (failure_ && !failure_reported_) {
    failure_reported_ = true;
    std::rethrow_exception(failure_);
  }
}

void BackgroundWriter::run() {
  std::unique_lock lock(mutex_);
  while (true) {
    changed_.wait(lock, [&] { return !tasks_.empty() || stopping_; });
    if (tasks_.empty() || failure_) return;  // stopping, with nothing (more) to do
    std::function<void()> task = std::move(tasks_.front());
    tasks_.pop_front();
    busy_ = true;
    lock.unlock();
    changed_.notify_all();  // room for a post()
    std::exception_ptr failure;
    try {
      task();
    } catch (...) {
      failure = std::current_exception();
    }
    lock.lock();
    busy_ = false;
    if (failure) {
      failure_ = failure;
      tasks_.clear();
    }
    changed_.notify_all();
  }
}

}  // namespace ks
