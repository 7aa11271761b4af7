#pragma once
// How far apart the team's cores are, and what it decides. A shared host may place two vCPUs on cores that
// share a cache (a cache line's round trip between them of some 100 ns) or far apart (several hundred),
// and may move them while a run goes on. Taking a partner's leftover work (engine/executor/shares.h) pays
// in the first case and costs in the second, so the executor measures the round trip now and then and
// Shares reads the verdict (bench/README.md has the measurements). Neither the measure nor the verdict
// changes any result.
#include <omp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <limits>

namespace ks {

// Above it the cores count as far apart: between the two clusters of round trips (bench/README.md).
inline constexpr double far_apart_round_trip_ns = 300.0;

// Whether a thread may take all the leftovers of a partner (near cores), or only help a partner that is
// far behind (far cores). Written by refresh_cross_core_verdict(), read by every Shares::run.
inline std::atomic<bool> cross_core_is_cheap{true};

// The round trip of a cache line between threads 0 and 1 of a two-thread team, in ns: `rounds` serves and
// returns, given up (infinity) after `give_up_seconds` (a partner the host has descheduled would otherwise
// hold thread 0 for a scheduler quantum). Zero when the team has one thread.
inline double team_round_trip_ns(int rounds, double give_up_seconds) {
  using WallClock = std::chrono::steady_clock;
  alignas(64) std::atomic<int> ball{0};
  alignas(64) std::atomic<bool> stop{false};
  double ns = 0.0;
#pragma omp parallel num_threads(2)
  if (omp_get_num_threads() == 2) {
    const bool server = omp_get_thread_num() == 0;
#pragma omp barrier
    if (server) {
      const WallClock::time_point start = WallClock::now();
      const WallClock::time_point give_up = start + std::chrono::duration_cast<WallClock::duration>(
                                                        std::chrono::duration<double>(give_up_seconds));
      bool returned = true;
      for (int i = 0; i < rounds && returned; ++i) {
        ball.store(2 * i + 1, std::memory_order_release);
        while (ball.load(std::memory_order_acquire) != 2 * i + 2)
          if (WallClock::now() > give_up) {
            returned = false;
            break;
          }
      }
      stop.store(true, std::memory_order_release);
      ns = returned ? std::chrono::duration<double>(WallClock::now() - start).count() / rounds * 1e9
                    : std::numeric_limits<double>::infinity();
    } else {
      for (int i = 0; i < rounds; ++i) {
        bool served = true;
        while (ball.load(std::memory_order_acquire) != 2 * i + 1)
          if (stop.load(std::memory_order_acquire)) {
            served = false;
            break;
          }
        if (!served) break;
        ball.store(2 * i + 2, std::memory_order_release);
      }
    }
  }
  return ns;
}

// Measures the round trip and sets cross_core_is_cheap from it; a team of one (one thread, or a call
// from inside a parallel region) leaves it as it is. The better of two tries of 32 rounds, each given up
// after 200 us: the first may find the partner's vCPU just woken and slow. Returns the round trip.
inline double refresh_cross_core_verdict() {
  if (omp_get_max_threads() < 2) return 0.0;
  const double ns = std::min(team_round_trip_ns(32, 200e-6), team_round_trip_ns(32, 200e-6));
  if (ns > 0.0) cross_core_is_cheap.store(ns < far_apart_round_trip_ns, std::memory_order_relaxed);
  return ns;
}

}  // namespace ks
