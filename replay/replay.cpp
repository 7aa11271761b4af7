#include "replay/replay.h"

#include <fmt/format.h>

#include <fstream>
#include <map>

#include "core/errors.h"
#include "io/checkpoint_hdf5.h"
#include "io/summary.h"
#include "run/run_case.h"
#include "scene/scene.h"

namespace ks {
namespace {

// step -> state hash, from a run's series.csv (the last column).
std::map<std::int64_t, std::string> series_hashes(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw IoError(fmt::format("{}: cannot read the run's series", file.string()));
  std::map<std::int64_t, std::string> hashes;
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line))
    hashes[std::stoll(line.substr(0, line.find(',')))] = line.substr(line.rfind(',') + 1);
  return hashes;
}

std::vector<nlohmann::json> read_events(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::vector<nlohmann::json> events;
  for (std::string line; std::getline(in, line);) events.push_back(nlohmann::json::parse(line));
  return events;
}

}  // namespace

nlohmann::json replay(const ReplayRequest& request) {
  std::int64_t from = request.from.value_or(0), to = request.to.value_or(0);
  nlohmann::json event = nullptr;
  std::string name;
  if (request.event) {
    const std::vector<nlohmann::json> events = read_events(request.run_dir / "events.jsonl");
    if (*request.event < 0 || *request.event >= static_cast<int>(events.size()))
      throw IoError(fmt::format("{}: no event {} (it has {})", (request.run_dir / "events.jsonl").string(),
                                *request.event, events.size()));
    event = events[*request.event];
    const std::int64_t onset = event["step"];
    from = std::max<std::int64_t>(0, onset - request.lead_steps);
    to = onset + request.after_steps;
    name = fmt::format("replay-event-{}", *request.event);
  } else {
    if (!request.from || !request.to || to <= from)
      throw IoError("replay: give --event K, or --from S --to S2 with S2 > S");
    name = fmt::format("replay-{}-{}", from, to);
  }
  if (!request.overrides.empty()) name += "-whatif";

  std::vector<std::string> skipped;  // corrupt ones are passed over, as a resume does
  const std::filesystem::path checkpoint = newest_usable_checkpoint(request.run_dir, skipped, from);
  std::vector<std::string> overrides = request.overrides;
  overrides.push_back("output.checkpoint_interval=0");  // a replay does not feed the run's ring
  const Scene scene = parse_scene(checkpoint_scene(checkpoint), overrides, "replay");
  const std::filesystem::path out = request.run_dir / name;
  std::filesystem::remove_all(out);
  RunOptions options{out, checkpoint.string(), request.threads, false, checkpoint, false, to};
  const nlohmann::json summary = run_case(scene, options).summary;

  // Every step the replay and the run both recorded, compared (a what-if is expected to differ).
  const auto original = series_hashes(request.run_dir / "series.csv");
  const auto replayed = series_hashes(out / "series.csv");
  std::int64_t compared = 0;
  nlohmann::json first_mismatch = nullptr;
  for (const auto& [step, hash] : replayed) {
    const auto match = original.find(step);
    if (match == original.end()) continue;
    ++compared;
    if (match->second != hash && first_mismatch.is_null())
      first_mismatch = {{"step", step}, {"run", match->second}, {"replay", hash}};
  }
  nlohmann::json report = {
      {"run", request.run_dir.string()},
      {"checkpoint", checkpoint.filename().string()},
      {"from_step", checkpoint_step(checkpoint)},
      {"skipped_checkpoints", skipped},
      {"to_step", summary["steps"]},
      {"event", event},
      {"what_if", request.overrides},
      {"hash_check", {{"steps_compared", compared}, {"first_mismatch", first_mismatch}}},
      {"status", summary["status"]},
      {"first_kick", summary["first_kick"]},
      {"events", summary["events"]},
      {"outputs", {{"folder", name}, {"series", "series.csv"}, {"events", "events.jsonl"}}}};
  if (event.is_object() && event["level"] == "kick") {
    const nlohmann::json& kick = summary["first_kick"];
    report["kick_reproduced"] = kick.is_object() && kick["step"] == event["step"];
  }
  write_json_file(out / "replay.json", report);
  return report;
}

}  // namespace ks
