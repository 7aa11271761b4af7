#pragma once
// Waiting for a partner thread's progress count. Most waits are short (a partner a few microseconds
// behind), and a spin sees the count within a cache line's round trip; but a partner the host has
// descheduled, or another process wanting this core, must not face a thread that spins for a scheduler
// quantum. So the wait spins for a while and then sleeps on a futex until the count is published; with
// OMP_WAIT_POLICY=passive (a machine busy with other work) it sleeps at once, as libgomp's own waits then
// do. It never calls sched_yield (std::atomic::wait does, before it sleeps): beside a busy process that
// hands the core away for a whole time slice (bench/README.md). Counts only grow and are compared modulo
// 2^32.
#include <linux/futex.h>
#include <strings.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdlib>

namespace ks {

inline std::chrono::microseconds spin_before_sleeping() {
  static const std::chrono::microseconds spin = [] {
    const char* policy = std::getenv("OMP_WAIT_POLICY");
    return std::chrono::microseconds(policy && strcasecmp(policy, "passive") == 0 ? 0 : 50);
  }();
  return spin;
}

inline bool count_reached(std::uint32_t count, std::uint32_t target) {
  return static_cast<std::int32_t>(count - target) >= 0;
}

// A count one thread publishes and others wait for, with how many of them sleep on it.
struct alignas(64) ProgressCount {
  std::atomic<std::uint32_t> value{0};
  std::atomic<std::uint32_t> sleepers{0};
};

// Sets the count and wakes whoever sleeps on it (a system call only when someone does).
inline void publish_count(ProgressCount& count, std::uint32_t value) {
  count.value.store(value, std::memory_order_seq_cst);
  if (count.sleepers.load(std::memory_order_seq_cst) != 0)
    syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&count.value), FUTEX_WAKE_PRIVATE, INT32_MAX, nullptr,
            nullptr, 0);
}

// Returns once the count has reached `target`; what its publisher wrote before is then visible.
inline void wait_for_count(ProgressCount& count, std::uint32_t target) {
  using WallClock = std::chrono::steady_clock;
  if (count_reached(count.value.load(std::memory_order_acquire), target)) return;
  constexpr int looks_between_clock_reads = 64;
  const WallClock::time_point stop_spinning = WallClock::now() + spin_before_sleeping();
  for (int looks = 1;; ++looks) {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();  // lets the core's other hyperthread run and the line settle
#endif
    if (count_reached(count.value.load(std::memory_order_acquire), target)) return;
    if (looks % looks_between_clock_reads == 0 && WallClock::now() >= stop_spinning) break;
  }
  // The sleeper announces itself before its last look, the publisher stores before it looks for
  // sleepers (both sequentially consistent): either the publisher sees the sleeper, or the sleeper sees
  // the count; and the futex sleeps only while the count is still what the sleeper saw.
  count.sleepers.fetch_add(1, std::memory_order_seq_cst);
  for (;;) {
    const std::uint32_t seen = count.value.load(std::memory_order_seq_cst);
    if (count_reached(seen, target)) break;
    syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&count.value), FUTEX_WAIT_PRIVATE, seen, nullptr,
            nullptr, 0);
  }
  count.sleepers.fetch_sub(1, std::memory_order_relaxed);
}

}  // namespace ks
