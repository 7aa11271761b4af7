#include "replay/replay.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <charconv>
#include <fstream>
#include <map>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/core/json_input.h"
#include "engine/scene/scene.h"
#include "io/checkpoint_hdf5.h"
#include "io/io_error.h"
#include "io/summary.h"
#include "log/log.h"
#include "probes/probe.h"
#include "replay/stage_hashes.h"
#include "replay/trace.h"
#include "run/run_case.h"

namespace ks {
namespace {

// A run's series.csv: the column names, and per step its fields as written (the state hash last).
struct Series {
  std::vector<std::string> columns;
  std::map<std::int64_t, std::vector<std::string>> rows;
};

Series read_series(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw IoError(fmt::format("{}: cannot read the run's series", file.string()));
  auto split = [](const std::string& line) {
    std::vector<std::string> fields;
    std::stringstream stream(line);
    for (std::string field; std::getline(stream, field, ',');) fields.push_back(field);
    return fields;
  };
  Series series;
  std::string line;
  std::getline(in, line);
  series.columns = split(line);
  if (series.columns.size() < 2 || series.columns.front() != "step" || series.columns.back() != "state_hash")
    throw IoError(
        fmt::format("{}: not a run's series (its header is not step,...,state_hash)", file.string()));
  while (std::getline(in, line)) {
    std::vector<std::string> fields = split(line);
    if (fields.size() != series.columns.size()) continue;  // a row cut short by a killed run
    std::int64_t step = 0;
    const std::string& first = fields.front();
    if (std::from_chars(first.data(), first.data() + first.size(), step).ec != std::errc())
      throw IoError(fmt::format("{}: a row whose step is not a number: {}", file.string(), line));
    series.rows[step] = std::move(fields);
  }
  return series;
}

std::vector<nlohmann::json> read_events(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::vector<nlohmann::json> events;
  try {
    for (std::string line; std::getline(in, line);)
      events.push_back(parse_json(line, fmt::format("{} line {}", file.string(), events.size())));
  } catch (const SceneError& error) {
    throw IoError(fmt::format("cannot read the run's events: {}", error.what()));
  }
  return events;
}

// A --region the grid can trace: min below max along every axis, inside the domain.
void check_region(const std::vector<double>& region, const Scene& scene) {
  const std::size_t d = scene.domain_size.size();
  if (region.size() != 2 * d)
    throw ReplayError(
        fmt::format("--region: expected {} numbers (min then max corner), found {}", 2 * d, region.size()));
  for (std::size_t axis = 0; axis < d; ++axis) {
    const double lo = region[axis], hi = region[d + axis];
    if (!(lo <= hi) || !(lo >= 0.0) || !(hi <= scene.domain_size[axis]))
      throw ReplayError(
          fmt::format("--region: expected min <= max within the domain [0, {}] along axis {}, found {} to {}",
                      scene.domain_size[axis], axis, lo, hi));
  }
}

// The box an event points at: a kick's region, a particle's or node's position, a set of cells.
TraceRegion event_region(const nlohmann::json& where, double h) {
  TraceRegion region;
  if (!where.is_object()) return region;
  if (where.contains("box")) {
    region.min = where["box"]["min"].get<std::vector<double>>();
    region.max = where["box"]["max"].get<std::vector<double>>();
  } else if (where.contains("x")) {
    region.min = region.max = where["x"].get<std::vector<double>>();
  } else if (where.contains("cells") && !where["cells"].empty()) {
    for (const nlohmann::json& cell : where["cells"]) {
      const std::vector<int> c = cell.get<std::vector<int>>();
      if (region.min.empty()) region.min.assign(c.size(), 1e300), region.max.assign(c.size(), -1e300);
      for (std::size_t d = 0; d < c.size(); ++d) {
        region.min[d] = std::min(region.min[d], c[d] * h);
        region.max[d] = std::max(region.max[d], (c[d] + 1) * h);
      }
    }
  }
  if (where.contains("particle_ids"))
    region.particle_ids = where["particle_ids"].get<std::vector<std::uint32_t>>();
  if (where.contains("particle")) region.particle_ids.push_back(where["particle"].get<std::uint32_t>());
  return region;
}

TraceBounds trace_bounds(const Scene& scene) {
  const SceneScales scales = scene_scales(scene);
  const ProbesSpec& probes = scene.probes;
  return {probes.kick.acceleration_g * scales.g, probes.J.min, probes.J.max,
          probes.kick.speed_factor * scales.free_fall_speed, probes.cfl.threshold};
}

// Over the steps both series hold in (from, to]: each column's range in the run and in the replay, for
// the columns where they differ (a what-if's effect on every probe at a glance).
nlohmann::json series_differences(const Series& run, const Series& replayed, std::int64_t from) {
  nlohmann::json differences = nlohmann::json::object();
  for (std::size_t c = 1; c + 1 < replayed.columns.size(); ++c) {
    const std::string& name = replayed.columns[c];
    const auto column = std::find(run.columns.begin(), run.columns.end(), name);
    if (column == run.columns.end() || name == "time") continue;
    const std::size_t rc = column - run.columns.begin();
    double run_min = 1e300, run_max = -1e300, new_min = 1e300, new_max = -1e300;
    for (const auto& [step, fields] : replayed.rows) {
      if (step <= from) continue;
      const double value = std::stod(fields[c]);
      if (std::isfinite(value)) new_min = std::min(new_min, value), new_max = std::max(new_max, value);
      const auto match = run.rows.find(step);
      if (match == run.rows.end()) continue;
      const double original = std::stod(match->second[rc]);
      if (std::isfinite(original))
        run_min = std::min(run_min, original), run_max = std::max(run_max, original);
    }
    if (run_min > run_max && new_min > new_max) continue;  // nothing finite on either side
    if (run_min == new_min && run_max == new_max) continue;
    auto range = [](double lo, double hi) {
      return lo > hi ? nlohmann::json(nullptr) : nlohmann::json{lo, hi};
    };
    differences[name] = {{"run", range(run_min, run_max)}, {"replay", range(new_min, new_max)}};
  }
  return differences;
}

nlohmann::json event_counts(const std::vector<nlohmann::json>& events, std::int64_t from, std::int64_t to) {
  std::map<std::string, int> counts;
  for (const nlohmann::json& e : events)
    if (e["step"] > from && e["step"] <= to) ++counts[e["probe"].get<std::string>()];
  return counts;
}

struct Plan {
  std::int64_t from = 0, to = 0;
  nlohmann::json event = nullptr;
  std::string name;
  std::filesystem::path checkpoint, out;
  std::vector<std::string> skipped;
  Scene scene;
};

// Every step the replay and the run both recorded, compared (a what-if is expected to differ): how many,
// and the first whose state hash differs (null when none).
nlohmann::json hash_check(const Series& original, const Series& replayed) {
  std::int64_t compared = 0;
  nlohmann::json first_mismatch = nullptr;
  for (const auto& [step, fields] : replayed.rows) {
    const auto match = original.rows.find(step);
    if (match == original.rows.end()) continue;
    ++compared;
    if (match->second.back() != fields.back() && first_mismatch.is_null())
      first_mismatch = {{"step", step}, {"run", match->second.back()}, {"replay", fields.back()}};
  }
  return {{"steps_compared", compared}, {"first_mismatch", first_mismatch}};
}

// The run kept one hash per step; a second replay to the mismatch, compared stage by stage with the first,
// tells a nondeterministic replay (and where) from a run made some other way. Adds its finding to
// `first_mismatch`.
template <int Dim>
void explain_mismatch(const ReplayRequest& request, const Plan& plan, const RunOptions& options,
                      const StageHashes& first, nlohmann::json& first_mismatch) {
  const std::int64_t step = first_mismatch["step"];
  RunOptions again = options;
  again.out_dir = plan.out / "second-replay";
  again.end_step = step;
  StageHashRecorder<Dim> second;
  run_scene<Dim>(plan.scene, again, {&second, {}});
  std::filesystem::remove_all(again.out_dir);
  if (const std::optional<Divergence> divergence = first_divergence(first, second.hashes())) {
    const char* in = divergence->in_particles ? "particles" : "grid";
    first_mismatch["diverging_stage"] = {
        {"step", divergence->step}, {"stage", to_string(divergence->stage)}, {"in", in}};
    first_mismatch["finding"] = fmt::format(
        "the replay is not deterministic: two replays from the same checkpoint first differ at step {}, "
        "stage {}, in the {}",
        divergence->step, to_string(divergence->stage), in);
    return;
  }
  nlohmann::json made_by = nullptr;
  std::ifstream in(request.run_dir / "summary.json");
  if (in) {
    const nlohmann::json run = nlohmann::json::parse(in, nullptr, false);
    if (run.is_object())
      made_by = {{"version", run.value("version", "")}, {"threads", run.value("threads", 0)}};
  }
  first_mismatch["run_made_by"] = made_by;
  first_mismatch["finding"] = fmt::format(
      "two replays agree stage by stage through step {}; the run differs from both there, so it was made "
      "another way (another build, machine or a changed checkpoint); the run kept one hash a step, so the "
      "stage cannot be told",
      step);
}

// A what-if's findings: its verdict on the kick, how every probe's series and the event counts differ.
void add_what_if(const ReplayRequest& request, const Plan& plan, const nlohmann::json& summary,
                 const Series& original, const Series& replayed, std::int64_t start, nlohmann::json& report) {
  const nlohmann::json& kick = summary["first_kick"];
  report["conformed_arrays"] = summary["resumed_from"]["conformed_arrays"];
  report["verdict"] =
      kick.is_object() ? fmt::format("still kicks, at step {} ({} particles)", kick["step"].get<long long>(),
                                     kick["region"]["particle_count"].get<long long>())
                       : fmt::format("no kick through step {} (status {})", summary["steps"].get<long long>(),
                                     summary["status"].get<std::string>());
  report["probe_differences"] = series_differences(original, replayed, start);
  report["event_counts"] = {
      {"run", event_counts(read_events(request.run_dir / "events.jsonl"), start, plan.to)},
      {"replay", event_counts(read_events(plan.out / "events.jsonl"), start, plan.to)}};
}

// trace.h5 and what it found: the first step and stage a region quantity left its bounds, the first of
// each kind, the peaks.
template <int Dim>
nlohmann::json trace_report(const ReplayRequest& request, const Plan& plan,
                            const TraceRecorder<Dim>& tracer) {
  write_trace(plan.out / "trace.h5", tracer.trace(),
              {{"run", request.run_dir.string()},
               {"checkpoint", plan.checkpoint.filename().string()},
               {"event", plan.event.is_object() ? plan.event["message"].get<std::string>() : "a window"},
               {"what_if", nlohmann::json(request.overrides).dump()},
               {"scene", plan.scene.resolved.dump()}});
  write_trace_xdmf(plan.out / "trace.h5", tracer.trace());
  const TraceBounds bounds = trace_bounds(plan.scene);
  const nlohmann::json findings = tracer.findings(bounds);
  const std::vector<std::int64_t>& steps = tracer.trace().steps;
  return {{"file", "trace.h5"},
          {"xdmf", "trace.xdmf"},
          {"steps", steps.empty() ? nlohmann::json(nullptr) : nlohmann::json{steps.front(), steps.back()}},
          {"particles", tracer.trace().particle_ids.size()},
          {"nodes", tracer.trace().node_positions.size() / Dim},
          {"margin_cells", request.margin_cells},
          {"bounds",
           {{"acceleration", bounds.acceleration},
            {"J", {bounds.J_min, bounds.J_max}},
            {"speed", bounds.speed},
            {"cfl", bounds.cfl}}},
          {"first_out_of_bounds", findings["first_out_of_bounds"]},
          {"first_of_each", findings["first_of_each"]},
          {"peaks", findings["peaks"]}};
}

// The region the trace follows: the event's, or the request's box.
template <int Dim>
TraceRegion trace_region(const ReplayRequest& request, const Plan& plan) {
  TraceRegion region = event_region(plan.event.is_object() ? plan.event["where"] : nlohmann::json(nullptr),
                                    plan.scene.cell_size);
  if (!request.region.empty()) {
    region.min.assign(request.region.begin(), request.region.begin() + Dim);
    region.max.assign(request.region.begin() + Dim, request.region.end());
  }
  return region;
}

template <int Dim>
nlohmann::json replay_window(const ReplayRequest& request, const Plan& plan) {
  const bool what_if = !request.overrides.empty();
  const std::int64_t start = checkpoint_step(plan.checkpoint);
  RunOptions options{.out_dir = plan.out,
                     .case_name = plan.checkpoint.string(),
                     .threads = request.threads,
                     .resume_from = plan.checkpoint,
                     .continue_outputs = false,
                     .end_step = plan.to,
                     .conform_arrays = what_if,
                     .log_file = ""};

  const TraceRegion region = trace_region<Dim>(request, plan);
  const std::int64_t anchor = plan.event.is_object() ? plan.event["step"].get<std::int64_t>() : plan.to;
  const bool tracing = request.trace_steps > 0 && static_cast<int>(region.min.size()) == Dim;
  if (tracing)
    logger().debug("trace from step {} of the region [{}] to [{}] grown by {} cell(s)",
                   std::max(start + 1, anchor - request.trace_steps), fmt::join(region.min, ", "),
                   fmt::join(region.max, ", "), request.margin_cells);
  TraceRecorder<Dim> tracer(region, request.margin_cells, std::max(start + 1, anchor - request.trace_steps),
                            plan.to);
  StageHashRecorder<Dim> stage_hashes;
  ObserverChain<Dim> observers;
  observers.add(&stage_hashes);
  if (tracing) observers.add(&tracer);
  const ObservedFields needs = tracing ? TraceRecorder<Dim>::needs() : ObservedFields{};
  const nlohmann::json summary = run_scene<Dim>(plan.scene, options, {&observers, needs}).summary;

  const Series original = read_series(request.run_dir / "series.csv");
  const Series replayed = read_series(plan.out / "series.csv");
  nlohmann::json hashes = hash_check(original, replayed);
  if (hashes["steps_compared"] == 0 && !what_if)
    throw IoError(fmt::format("{}: none of the window's steps {}..{} is in the run's series to compare with",
                              (request.run_dir / "series.csv").string(), start, plan.to));
  if (!hashes["first_mismatch"].is_null() && !what_if) {
    explain_mismatch<Dim>(request, plan, options, stage_hashes.hashes(), hashes["first_mismatch"]);
    warn("replay.hash_mismatch", "the state hash first differs from the run's at step {}: {}",
         hashes["first_mismatch"]["step"].get<long long>(),
         hashes["first_mismatch"]["finding"].get<std::string>());
  }
  logger().info("hash check: {} steps compared with the run", hashes["steps_compared"].get<long long>());

  nlohmann::json report = {
      {"run", request.run_dir.string()},
      {"checkpoint", plan.checkpoint.filename().string()},
      {"from_step", start},
      {"skipped_checkpoints", plan.skipped},
      {"to_step", summary["steps"]},
      {"event", plan.event},
      {"what_if", request.overrides},
      {"hash_check", hashes},
      {"status", summary["status"]},
      {"first_kick", summary["first_kick"]},
      {"events", summary["events"]},
      {"outputs", {{"folder", plan.name}, {"series", "series.csv"}, {"events", "events.jsonl"}}}};
  if (plan.event.is_object() && plan.event["level"] == "kick") {
    const nlohmann::json& kick = summary["first_kick"];
    report["kick_reproduced"] = kick.is_object() && kick["step"] == plan.event["step"];
  }
  if (what_if) add_what_if(request, plan, summary, original, replayed, start, report);
  if (tracing) {
    report["trace"] = trace_report<Dim>(request, plan, tracer);
    report["outputs"]["trace"] = "trace.h5";
  } else {
    report["trace"] = {{"skipped", request.trace_steps <= 0 ? "--trace-steps 0"
                                                            : "the event names no region: give --region"}};
  }
  return report;
}

}  // namespace

nlohmann::json replay(const ReplayRequest& request) {
  Plan plan;
  plan.from = request.from.value_or(0), plan.to = request.to.value_or(0);
  if (request.event) {
    const std::vector<nlohmann::json> events = read_events(request.run_dir / "events.jsonl");
    if (*request.event < 0 || *request.event >= static_cast<int>(events.size()))
      throw ReplayError(fmt::format("{}: no event {} (it has {})",
                                    (request.run_dir / "events.jsonl").string(), *request.event,
                                    events.size()));
    plan.event = events[*request.event];
    const std::int64_t onset = plan.event["step"];
    plan.from = std::max<std::int64_t>(0, onset - request.lead_steps);
    plan.to = onset + request.after_steps;
    plan.name = fmt::format("replay-event-{}", *request.event);
  } else {
    if (!request.from || !request.to || plan.to <= plan.from)
      throw ReplayError("replay: give --event K, or --from S --to S2 with S2 > S");
    plan.name = fmt::format("replay-{}-{}", plan.from, plan.to);
  }
  if (!request.overrides.empty()) plan.name += "-whatif";

  // Corrupt checkpoints are passed over, as a resume does.
  plan.checkpoint = newest_usable_checkpoint(request.run_dir, plan.skipped, plan.from);
  std::vector<std::string> overrides = request.overrides;
  overrides.push_back("output.checkpoint_interval=0");  // a replay does not feed the run's ring
  plan.scene = parse_scene(checkpoint_scene(plan.checkpoint), overrides, "replay");
  if (!request.region.empty()) check_region(request.region, plan.scene);
  plan.out = request.run_dir / plan.name;
  std::filesystem::remove_all(plan.out);
  std::filesystem::create_directories(plan.out);
  const LogFile log(plan.out / "replay.log");
  const WarningCount warnings;
  logger().info("replay of {} ({}) from {}, steps {}..{}{}, into {}", request.run_dir.string(),
                plan.event.is_object() ? plan.event["message"].get<std::string>() : "a window",
                plan.checkpoint.filename().string(), checkpoint_step(plan.checkpoint), plan.to,
                request.overrides.empty() ? "" : " (what-if)", plan.out.string());
  for (const std::string& why : plan.skipped) warn("checkpoint.skipped", "skipped {}", why);
  nlohmann::json report =
      plan.scene.dimension == 3 ? replay_window<3>(request, plan) : replay_window<2>(request, plan);
  report["warnings"] = {{"total", warnings.total()}, {"by_kind", warnings.by_kind()}};
  report["outputs"]["log"] = "replay.log";
  write_json_file(plan.out / "replay.json", report);
  return report;
}

}  // namespace ks
