#pragma once
// `kickscope replay`: re-runs a window of a finished run from one of its checkpoints, bit for bit, and
// checks every step's state hash against the run's series.csv (and, on a mismatch, tells the stage from a
// second replay); traces the event's region at every stage into trace.h5 and names the first step and
// stage where its quantities leave their bounds; with --set, the same window with another variant from
// the checkpoint on (a what-if): whether the kick still happens and how the probes differ.
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace ks {

// The replay layer's error: a request the run cannot serve as asked (no such event, no window, a region of
// the wrong size). Bad input: exit code 2.
class ReplayError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ReplayRequest {
  std::filesystem::path run_dir;
  std::optional<int> event;              // the event's line in events.jsonl, from 0
  std::optional<std::int64_t> from, to;  // or a window of steps
  std::vector<std::string> overrides;    // a what-if variant (empty: the run's own)
  std::int64_t lead_steps = 200;         // --event: start at least this many steps before its onset
  std::int64_t after_steps = 20;         // --event: end this many steps after it
  int threads = 1;
  // Deep diagnostics (trace.h5): this many steps before the event's onset (or the window's end) to the
  // end, of the event's region (or `region`, min then max corner, m) grown by margin_cells; 0: none.
  std::int64_t trace_steps = 50;
  int margin_cells = 3;
  std::vector<double> region;
};

// Runs the replay into run_dir/replay-event-K (or replay-S-S2), writes replay.json there and returns
// it. Throws ReplayError (a request it cannot serve), IoError (no usable checkpoint early enough, an
// unreadable run folder) or SceneError (a --set the checkpoint's scene cannot take).
nlohmann::json replay(const ReplayRequest& request);

}  // namespace ks
