#pragma once
// The round trip of a cache line between the two threads of an OpenMP team, in ns: what every barrier
// and every node written by one core and read by the other costs. On a shared host it is not a constant
// of the machine: the two vCPUs of this kind were measured at ~110 ns (cores that share a cache) and at
// ~480 ns (far apart) within the same hour, and the two-thread speedup follows it, while two independent
// copies of a loop do not notice. The benchmark prints it beside the speedups it measures.
#include <omp.h>

#include <atomic>
#include <chrono>

namespace ks_bench {

inline double core_round_trip_ns(int rounds = 20000) {
  alignas(64) std::atomic<int> ball{0};
  double seconds = 0.0;
#pragma omp parallel num_threads(2)
  {
    if (omp_get_num_threads() == 2) {
      const int me = omp_get_thread_num();
#pragma omp barrier
      const auto start = std::chrono::steady_clock::now();
      // Thread 0 serves odd values, thread 1 returns even ones.
      for (int i = 0; i < rounds; ++i) {
        const int serve = 2 * i + 1, back = 2 * i + 2;
        if (me == 0) {
          ball.store(serve, std::memory_order_release);
          while (ball.load(std::memory_order_acquire) != back) {
          }
        } else {
          while (ball.load(std::memory_order_acquire) != serve) {
          }
          ball.store(back, std::memory_order_release);
        }
      }
      if (me == 0) seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }
  }
  return seconds / rounds * 1e9;
}

}  // namespace ks_bench
