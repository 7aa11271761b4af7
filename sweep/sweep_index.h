#pragma once
// DIR/sweep.json, the index of a sweep's runs (README "Sweeps"): each run's name, variant, key, status
// and summary. Built from what DIR already holds, so a sweep run again reuses every run whose
// summary.json is finished and has the run's key, and runs again those that crashed, were interrupted
// or whose scene changed. Local and MPI sweeps keep it through this one class.
#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sweep/run_process.h"
#include "sweep/sweep_matrix.h"

namespace ks {

class SweepIndex {
 public:
  // `execution` describes how the sweep runs (mode, jobs or ranks, threads), for sweep.json.
  SweepIndex(const SweepMatrix& matrix, const std::filesystem::path& out_dir, nlohmann::json execution);

  // The runs to (re)do, in the matrix's order.
  const std::vector<std::size_t>& to_run() const { return to_run_; }
  std::filesystem::path run_dir(std::size_t run) const;
  void started(std::size_t run);
  // Records how the child ended and, from its summary.json, how the run ended.
  void finished(std::size_t run, const RunProcessOutcome& outcome);

  // Writes sweep.json: at once when `now`, else at most once a second (a big sweep's runs end often).
  void write(bool now);
  // "12/24 done (4 reused), 2 running, 1 failed, ETA 1 min 20 s" for the progress line.
  std::string progress(int parallel_runs) const;
  // 0 when every run has a summary, 1 when some failed (docs/cli.md, exit codes).
  int exit_code() const;
  // How many runs have a summary.json (finished now or reused).
  std::size_t summaries() const;
  std::string closing_line() const;

 private:
  std::size_t count(const std::string& status) const;
  // Runs that went to their end with a kick on the way ("completed" is the status of both kinds).
  std::size_t completed_with_kick() const;

  const SweepMatrix& matrix_;
  std::filesystem::path out_dir_;
  nlohmann::json execution_;
  nlohmann::json runs_ = nlohmann::json::array();
  std::vector<std::size_t> to_run_;
  std::size_t reused_ = 0;
  double run_seconds_ = 0.0;  // wall time of the runs finished by this invocation
  std::size_t runs_finished_ = 0;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point last_write_{};
};

}  // namespace ks
