#pragma once
// How fast each thread works through particles, and the shares of the step's partition that follow from
// it. A shared host may run one vCPU slower than the other for minutes at a time; equal shares then leave
// the faster thread waiting at every barrier, and taking its partner's work costs cache traffic when the
// cores are far apart (engine/executor/shares.h). So the partition gives each thread a part of the
// particles in proportion to its measured speed. The parts only decide which thread does which item, never
// what an item does: the results are the same for any partition.
#include <algorithm>
#include <cstdint>
#include <vector>

namespace ks {

// One thread's work since the last rebalance; a cache line each, written by its own thread only.
struct alignas(64) ThreadPace {
  double seconds = 0.0;
  std::int64_t particles = 0;
};

// The next fractions of the particles per share (summing to 1) from the last ones and each thread's pace
// (as many): a tenth of the way to the fractions that would have evened the threads' times, so that a
// noisy step moves the split little, and no share below a quarter of an equal one. The last fractions
// while a thread has measured nothing.
inline std::vector<double> next_share_fractions(const std::vector<double>& last,
                                                const std::vector<ThreadPace>& pace) {
  const std::size_t threads = pace.size();
  std::vector<double> speed(threads);  // particles per second
  double total_speed = 0.0;
  for (std::size_t t = 0; t < threads; ++t) {
    if (pace[t].seconds <= 0.0 || pace[t].particles <= 0) return last;
    speed[t] = pace[t].particles / pace[t].seconds;
    total_speed += speed[t];
  }
  constexpr double step_towards = 0.1;
  const double lowest = 0.25 / threads;
  std::vector<double> next(threads);
  double raised = 0.0, spare = 0.0;  // what the shares under `lowest` get, what the others have above it
  for (std::size_t t = 0; t < threads; ++t) {
    next[t] = last[t] + step_towards * (speed[t] / total_speed - last[t]);  // sums to 1 as `last` does
    if (next[t] < lowest)
      raised += lowest - next[t];
    else
      spare += next[t] - lowest;
  }
  for (double& fraction : next)
    fraction = fraction < lowest ? lowest : fraction - raised * (fraction - lowest) / spare;
  return next;
}

}  // namespace ks
