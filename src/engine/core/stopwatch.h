#pragma once
// Wall time since construction, for the run's account of where its time goes (summary.json's
// wall_seconds_by_part). It reads the clock only.
#include <chrono>

namespace ks {

class Stopwatch {
 public:
  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

}  // namespace ks
