#pragma once
// Running a case (`kickscope run`): the engine, its observers (the probes and any extra one, such as a
// replay's tracer) and its output files wired together: one scene from its start (or a checkpoint) to its
// end time, a blow-up or the policy's stop, writing summary.json, series.csv, events.jsonl, run.log,
// checkpoints/ and the frames into the output folder (docs/files.md).
#include <cstdint>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "engine/scene/scene.h"
#include "engine/simulation/stage_observer.h"

namespace ks {

struct RunOptions {
  std::filesystem::path out_dir = {};
  std::string case_name = {};  // the case file as given, for the summary
  int threads = 1;
  bool progress = false;                   // a live progress line on stderr (for terminals)
  std::filesystem::path resume_from = {};  // a checkpoint of a run in out_dir to continue from (empty: start)
  bool continue_outputs = true;            // resuming: continue out_dir's series and events (false: new ones)
  std::int64_t end_step = -1;              // stop after this step (a replay window), -1: at the end time
  bool conform_arrays = false;  // resuming another variant's state (a what-if): Simulation::conform
  // The run's log in out_dir, every line logged while it runs (appended to when resuming with
  // continue_outputs); empty: none (a replay keeps its own).
  std::string log_file = "run.log";
};

struct RunOutcome {
  nlohmann::json summary;  // what summary.json holds
};

// Runs the scene; throws IoError when an output cannot be written. A run that blows up is an outcome
// (status "blew-up"), not an error.
RunOutcome run_case(const Scene& scene, const RunOptions& options);

template <int Dim>
class Probe;

// What a caller adds to the run besides the scene's probes: an observer (a replay's tracer) with the
// fields it needs computed, and probes of its own (examples/custom_probe/), which join the scene's
// probes (ProbeSet::attach; the scene's probes.enabled must be true): their columns go to series.csv,
// their events to events.jsonl and the log, their memory to the checkpoints. The caller keeps them alive.
template <int Dim>
struct ExtraObserver {
  StageObserver<Dim>* observer = nullptr;
  ObservedFields needs = {};
  std::vector<Probe<Dim>*> probes = {};
};
// run_case for a scene of dimension Dim, shown also to `extra`.
template <int Dim>
RunOutcome run_scene(const Scene& scene, const RunOptions& options, const ExtraObserver<Dim>& extra);

// Throws CheckpointError unless `checkpoint` reads back whole (its digest, its particles' state hash) and
// holds the scene of the run in `run_dir` (its scene.json, written when the run started; end_time and
// probes.policy aside, which a resume may change).
void check_usable_checkpoint(const std::filesystem::path& run_dir, const std::filesystem::path& checkpoint);
// The newest checkpoint of DIR/checkpoints at or before step `at_most` that check_usable_checkpoint
// accepts; those skipped on the way (corrupt, truncated, unreadable for any reason, or of another scene)
// are named in `skipped`. Throws CheckpointError when there is none, saying why the newest was refused: a
// resume or a replay never starts over.
std::filesystem::path newest_usable_checkpoint(
    const std::filesystem::path& run_dir, std::vector<std::string>& skipped,
    std::int64_t at_most = std::numeric_limits<std::int64_t>::max());
// The resolved scene a checkpoint was written by.
nlohmann::json checkpoint_scene(const std::filesystem::path& checkpoint);

}  // namespace ks
