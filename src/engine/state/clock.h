#pragma once
#include <cstdint>

namespace ks {

// Simulated time. Part of the hashed state: a restart must resume the same sequence of time steps.
struct Clock {
  double time = 0.0;      // s
  std::int64_t step = 0;  // completed steps
  double last_dt = 0.0;   // s, the step that led here
};

}  // namespace ks
