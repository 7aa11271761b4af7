#pragma once
// One run of a sweep as a child process `kickscope run CASE --out DIR/runs/NAME --threads T --set ...`:
// a crash or a blow-up of one run never takes the sweep down. The child dies with the sweep (Linux
// PR_SET_PDEATHSIG), so a killed sweep leaves no run going on behind it; its folder has no summary.json
// and the next sweep runs it again.
#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <optional>

#include "reports/sweep/sweep_matrix.h"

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

}  // namespace ks
