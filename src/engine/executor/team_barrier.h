#pragma once
// A barrier for the team of a parallel region, and the team jobs that run behind one. Each thread counts
// its arrivals in a cache line of its own and waits, spinning a while and then sleeping
// (engine/executor/spin_wait.h), until every other thread of the team has arrived as often: one cache
// line's trip, several times cheaper than libgomp's barrier and far cheaper than a region's fork and join
// (bench/README.md). So passes that follow each other can share one region, a barrier apart
// (engine/executor/executor.h).
#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <type_traits>
#include <vector>

#include "engine/executor/spin_wait.h"

namespace ks {

class TeamBarrier {
 public:
  // Made before the region, for a team of up to omp_get_max_threads() threads.
  TeamBarrier() : arrivals_(std::max(omp_get_max_threads(), 1)) {}

  // Called by every thread of the region, the same number of times.
  void wait() {
    const int team = omp_get_num_threads(), thread = omp_get_thread_num();
    if (team >
        static_cast<int>(
            arrivals_.size())) {  // a team larger than the one planned for (num_threads above the maximum)
#pragma omp barrier
      return;
    }
    ProgressCount& mine = arrivals_[thread];
    const std::uint32_t arrived = mine.value.load(std::memory_order_relaxed) + 1;
    publish_count(mine, arrived);
    for (int other = 0; other < team; ++other)
      if (other != thread) wait_for_count(arrivals_[other], arrived);
  }

 private:
  std::vector<ProgressCount> arrivals_;  // per thread: its arrivals
};

// A job for every thread of a region, after a pass and a barrier (the pass's team waits for each other
// first), given the region's barrier for its own phases; NoTeamJob when there is none.
struct NoTeamJob {
  void operator()(TeamBarrier&) const {}
};
template <class Job>
inline constexpr bool is_team_job = !std::is_same_v<std::remove_cvref_t<Job>, NoTeamJob>;

}  // namespace ks
