#pragma once
// Parallel passes over independent work items (particles, chunks of particles, node tiles): each thread
// owns a contiguous share and works through it front to back; a thread done with its own share then takes
// items its partners have not started. Owning a share keeps each item on the core that touched it in the
// last pass (the step's passes split alike). A taken item is worked out of the partner's cache, which is
// cheap when the cores share a cache and dear when they sit far apart (engine/executor/cross_core.h): so a
// thread takes all of a partner's leftovers while the cores are near, and when they are far only helps a
// partner that still has more than half of its share to go (one the host has slowed to less than half the
// speed). The measurements behind the rule are in bench/README.md.
// Which thread does an item never changes what the item does, so the results are the same for any thread
// count.
#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <memory>
#include <span>
#include <vector>

#include "engine/executor/cross_core.h"

namespace ks {

class Shares {
 public:
  // `bounds`: share s holds items bounds[s] .. bounds[s + 1] - 1, one share per thread of the region.
  explicit Shares(std::vector<std::ptrdiff_t> bounds)
      : bounds_(std::move(bounds)), next_(std::make_unique<Cursor[]>(bounds_.size() - 1)) {
    for (std::size_t s = 0; s + 1 < bounds_.size(); ++s)
      next_[s].item.store(bounds_[s], std::memory_order_relaxed);
  }
  // The shares `bounds` gives (ParticleBins::particle_bounds(): the step's partition) when they cover the
  // n items, else equal ones for the threads of the next parallel region.
  static std::vector<std::ptrdiff_t> bounds_of(std::ptrdiff_t n, std::span<const std::ptrdiff_t> bounds) {
    if (bounds.size() >= 2 && bounds.front() == 0 && bounds.back() == n)
      return {bounds.begin(), bounds.end()};
    const int threads = omp_get_max_threads();
    std::vector<std::ptrdiff_t> even(threads + 1);
    for (int t = 0; t <= threads; ++t) even[t] = n * t / threads;
    return even;
  }
  static Shares of(std::ptrdiff_t n, std::span<const std::ptrdiff_t> bounds) {
    return Shares(bounds_of(n, bounds));
  }

  int count() const { return static_cast<int>(bounds_.size()) - 1; }
  std::ptrdiff_t bound(int share) const { return bounds_[share]; }

  // Called by every thread of a parallel region: f(begin, end) on runs of at most `grain` items of its own
  // share, then on runs of the other shares: all that is left of them while the cores are near, and when
  // they are far, of a partner's share until half of it is left to the owner (and all of a share that no
  // thread of the team owns). Every item is handed out exactly once, whatever the team's size:
  // an owner always works its own share to the end.
  template <class F>
  void run(std::ptrdiff_t grain, F&& f) {
    const int shares = count(), thread = omp_get_thread_num(), team = omp_get_num_threads();
    const bool take_all = cross_core_is_cheap.load(std::memory_order_relaxed);
    for (int k = 0; k < shares; ++k) {  // from its own share on
      const int s = (thread + k) % shares;
      Cursor& cursor = next_[s];
      const std::ptrdiff_t end = bounds_[s + 1];
      const bool only_help = k > 0 && s < team && !take_all;  // a partner's share, cores far apart
      const std::ptrdiff_t take_below = only_help ? end - (end - bounds_[s]) / 2 : end;
      // A relaxed look first: a share with nothing to take is skipped without writing to its cache line.
      while (cursor.item.load(std::memory_order_relaxed) < take_below) {
        const std::ptrdiff_t begin = cursor.item.fetch_add(grain, std::memory_order_relaxed);
        if (begin >= end) break;
        f(begin, std::min(begin + grain, end));
      }
    }
  }

 private:
  struct alignas(64) Cursor {  // a cache line each: the owner's claims do not bounce the partner's line
    std::atomic<std::ptrdiff_t> item{0};
  };
  std::vector<std::ptrdiff_t> bounds_;
  std::unique_ptr<Cursor[]> next_;
};

}  // namespace ks
