#pragma once
// The live progress line of `kickscope run` on a terminal (stderr): simulated time, step, steps per second
// and the time left, at most twice a second. A log line clears it first (log/log.h).
#include <algorithm>
#include <cstdint>
#include <cstdio>

#include "log/log.h"

namespace ks {

class ProgressLine {
 public:
  explicit ProgressLine(bool enabled) : enabled_(enabled) {}
  void update(double time, double end_time, std::int64_t steps, double wall) {
    if (!enabled_ || wall - last_ < 0.5) return;
    last_ = wall;
    const double rate = steps / std::max(wall, 1e-9);
    const double eta = time > 0.0 ? wall * (end_time - time) / time : 0.0;
    std::fprintf(stderr, "\r  t = %.4f / %.4g s   step %lld   %.0f steps/s   ETA %.0f s   ", time, end_time,
                 static_cast<long long>(steps), rate, eta);
    set_progress_line_shown(true);
  }
  void finish() {
    if (!enabled_) return;
    std::fprintf(stderr, "\r%80s\r", "");
    set_progress_line_shown(false);
  }

 private:
  bool enabled_;
  double last_ = -1.0;
};

}  // namespace ks
