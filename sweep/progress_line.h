#pragma once
// A sweep's one-line progress on stderr, redrawn at most twice a second, for terminals only. A log line
// clears it first (log/log.h).
#include <chrono>
#include <cstdio>
#include <string>

#include "log/log.h"

namespace ks {

class SweepProgressLine {
 public:
  explicit SweepProgressLine(bool enabled) : enabled_(enabled) {}
  void show(const std::string& text, bool now = false) {
    const auto clock = std::chrono::steady_clock::now();
    if (!enabled_ || (!now && clock - last_ < std::chrono::milliseconds(500))) return;
    last_ = clock;
    std::fprintf(stderr, "\r\033[K%s", text.c_str());
    set_progress_line_shown(true);
  }
  void finish() {
    if (!enabled_) return;
    std::fprintf(stderr, "\r\033[K");
    set_progress_line_shown(false);
  }

 private:
  bool enabled_;
  std::chrono::steady_clock::time_point last_{};
};

}  // namespace ks
