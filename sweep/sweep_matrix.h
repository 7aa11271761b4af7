#pragma once
// A sweep matrix (cases/sweeps/*.json, README "Sweeps"): a base case, `--set` values for every run, and
// axes of `--set` values whose cartesian product, less the excluded combinations, is the sweep's runs.
// Loading it validates the matrix and every run's scene, so a bad value stops the sweep before it
// writes anything (SceneError: the JSON path, what was expected, what was found).
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "engine/core/errors.h"

namespace ks {

inline constexpr double kMaxSweepCombinations = 1e4;  // runs of a matrix, excluded ones counted

struct SweepRun {
  std::string name;                    // the run's folder under DIR/runs/: product index and axis values
  nlohmann::json variant;              // {"axis path": value, ...}, the axes' values of this run
  std::vector<std::string> overrides;  // every --set of the run: the matrix's `set`, then the axes'
  std::string key;                     // scene_key of the run's resolved scene
};

struct SweepMatrix {
  std::filesystem::path file;       // the matrix as given
  std::filesystem::path case_file;  // the base case, resolved against the matrix's folder
  nlohmann::json document;          // the matrix as read
  std::vector<SweepRun> runs;       // in product order, the first axis slowest
  std::size_t excluded = 0;         // combinations left out by `exclude`
};

SweepMatrix load_sweep_matrix(const std::filesystem::path& file);

// SceneError at AT.KEY for a key of `object` that is not one of `keys`.
void require_known_keys(const nlohmann::json& object, const std::string& at,
                        const std::vector<std::string>& keys);
// A `set` object {"scene field path": value} as `kickscope run --set` assignments (SceneError at `at`
// when it is not an object).
std::vector<std::string> set_assignments(const nlohmann::json& set, const std::string& at);

// What identifies a run's outcome: xxHash3 of the resolved scene's JSON text (16 hex digits). A run
// folder whose summary.json has a scene with this key holds this run's result.
std::string scene_key(const nlohmann::json& resolved_scene);

}  // namespace ks
