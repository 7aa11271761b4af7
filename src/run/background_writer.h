#pragma once
// A run's slow outputs (frames, checkpoints: HDF5 files, each made durable with fsync) written by a thread
// of their own, from copies the run loop made at the step they belong to, while the next steps run. The
// tasks run one at a time in the order posted, so the files come out byte for byte as if written in line.
// At most `capacity` tasks wait; post() blocks beyond (a run that outpaces its disk waits for it). The
// first task to throw stops the rest: its error comes back from the next post(), check() or drain().
#include <condition_variable>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>

namespace ks {

class BackgroundWriter {
 public:
  explicit BackgroundWriter(int capacity = 2);
  // Finishes the tasks posted (unless one failed), then stops the thread; never throws.
  ~BackgroundWriter();
  BackgroundWriter(const BackgroundWriter&) = delete;
  BackgroundWriter& operator=(const BackgroundWriter&) = delete;

  void post(std::function<void()> task);
  // Rethrows a failed task's error, if any; does not wait.
  void check();
  // Waits until every task posted has run; rethrows a failed task's error.
  void drain();

 private:
  void run();
  void rethrow_locked();

  const std::size_t capacity_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<std::function<void()>> tasks_;
  bool busy_ = false, stopping_ = false;
  std::exception_ptr failure_;
  bool failure_reported_ = false;
  std::thread thread_;  // last: it starts once the members above exist
};

}  // namespace ks
