#pragma once
// One run of a sweep as a child process `kickscope run CASE --out DIR/runs/NAME --threads T --set ...`:
// a crash or a blow-up of one run never takes the sweep down. The child dies with the sweep (Linux
// PR_SET_PDEATHSIG), so a killed sweep leaves no run going on behind it; its folder has no summary.json
// and the next sweep runs it again.
#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <optional>
#include <thread>
#include <vector>

#include "sweep/sweep_matrix.h"

namespace ks {

struct RunProcessOutcome {
  int exit_code = -1;  // the child's exit code, -1 when a signal ended it
  int signal = 0;      // the signal that ended it, 0 when it exited
  double wall_seconds = 0.0;
};

class RunProcess {
 public:
  // Clears the run's folder (what an interrupted attempt left) and starts the child, its stdout and
  // stderr into the folder's console.log. Throws IoError when it cannot.
  RunProcess(const SweepMatrix& matrix, const SweepRun& run, const std::filesystem::path& run_dir,
             int threads);
  // The outcome once the child has ended (the child is reaped), else nothing; never blocks.
  std::optional<RunProcessOutcome> poll();
  // Blocks until the child has ended.
  RunProcessOutcome wait();

 private:
  RunProcessOutcome outcome_of(int status) const;

  pid_t pid_;
  std::chrono::steady_clock::time_point start_;
};

// Runs the child `start(k)` returns for each k of `order`, at most `jobs` at a time, the next started as
// soon as one ends; `finished(k, outcome)` as each ends, `after_poll(any_finished)` after every look.
template <class Start, class Finished, class AfterPoll>
void run_children(const std::vector<std::size_t>& order, int jobs, Start&& start, Finished&& finished,
                  AfterPoll&& after_poll) {
  std::map<std::size_t, RunProcess> running;
  auto next = order.begin();
  while (next != order.end() || !running.empty()) {
    for (; next != order.end() && static_cast<int>(running.size()) < jobs; ++next)
      running.emplace(*next, start(*next));
    bool any_finished = false;
    for (auto it = running.begin(); it != running.end();) {
      if (const auto outcome = it->second.poll()) {
        finished(it->first, *outcome);
        it = running.erase(it);
        any_finished = true;
      } else {
        ++it;
      }
    }
    after_poll(any_finished);
    if (!any_finished) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

}  // namespace ks
