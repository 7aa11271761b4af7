#pragma once
// Waiting for a partner thread's progress flag. Most waits are short (a partner a few microseconds
// behind), and a spin catches the flag within a cache line's round trip; but a partner the host has
// descheduled, or another process wanting this core, must not face a thread that spins for a scheduler
// quantum. So the wait spins for a while, then gives the core away between looks.
#include <chrono>
#include <thread>

namespace ks {

template <class Ready>
void wait_until(Ready&& ready) {
  using WallClock = std::chrono::steady_clock;
  constexpr std::chrono::microseconds spin_for{50};
  constexpr int looks_between_clock_reads = 64;
  if (ready()) return;
  const WallClock::time_point stop_spinning = WallClock::now() + spin_for;
  bool spinning = true;
  for (int looks = 1; !ready(); ++looks) {
    if (!spinning) {
      std::this_thread::yield();
    } else {
#if defined(__x86_64__) || defined(__i386__)
      __builtin_ia32_pause();  // lets the core's other hyperthread run and the line settle
#endif
      if (looks % looks_between_clock_reads == 0) spinning = WallClock::now() < stop_spinning;
    }
  }
}

}  // namespace ks
