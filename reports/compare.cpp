#include "reports/compare.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <tuple>

#include "io/io_error.h"
#include "io/summary.h"
#include "reports/metric_table.h"
#include "reports/python_plots.h"
#include "reports/report_error.h"
#include "reports/report_html.h"

namespace ks {

namespace {

using Json = nlohmann::json;
using Flat = std::map<std::string, Json>;

// The pictures `kickscope render` leaves in a run folder that report.md links to, by label.
const std::pair<const char*, const char*> kRunPictures[] = {{"animation", "render/run.gif"},
                                                            {"energy", "render/energy.png"},
                                                            {"pressure", "render/pressure_depth.png"}};

// The picture `kickscope render` drew of a run's first kick (render/kick-EEE-step-NNNNNNNNN.png, EEE the
// event's line in events.jsonl): of those at the kick's step, the lowest line, the first event of the step.
std::optional<std::string> first_kick_picture(const std::filesystem::path& render_dir, std::int64_t step) {
  if (!std::filesystem::is_directory(render_dir)) return std::nullopt;
  const std::string suffix = fmt::format("-step-{:09d}.png", step);
  std::optional<std::string> first;
  for (const auto& entry : std::filesystem::directory_iterator(render_dir)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("kick-", 0) == 0 && name.size() > suffix.size() &&
        name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0 && (!first || name < *first))
      first = name;
  }
  return first;
}

// Leaves of a JSON document by path ("solver.kernel", "bodies[0].max"); arrays of plain values are leaves.
void flatten(const Json& value, const std::string& path, Flat& out) {
  const bool has_objects = value.is_array() && std::any_of(value.begin(), value.end(),
                                                           [](const Json& v) { return v.is_structured(); });
  if (value.is_object()) {
    for (const auto& [key, child] : value.items()) flatten(child, path.empty() ? key : path + "." + key, out);
  } else if (has_objects) {
    for (std::size_t i = 0; i < value.size(); ++i) flatten(value[i], fmt::format("{}[{}]", path, i), out);
  } else {
    out[path] = value;
  }
}

// A run's variant: every leaf of its resolved scene but the scene's name, which labels rather than varies.
Flat scene_fields(const RunFolder& run) {
  Flat fields;
  flatten(run.summary.at("scene"), "", fields);
  fields.erase("name");
  return fields;
}

// The fields of `fields` whose value differs from (or is absent in) `base`, and those of `base` it lacks.
Json variant_against(const Flat& fields, const Flat& base, const std::set<std::string>& ignored = {}) {
  Json diff = Json::object();
  for (const auto& [path, value] : fields)
    if (!ignored.count(path) && (!base.count(path) || base.at(path) != value)) diff[path] = value;
  for (const auto& [path, value] : base)
    if (!ignored.count(path) && !fields.count(path)) diff[path] = nullptr;
  return diff;
}

// The default baseline: the run whose scene differs from all the others in the fewest fields in total (the
// centre of a sweep: in a one-axis-at-a-time sweep, the base case), the first by name on a tie. Counted per
// field from how often each value occurs, so it costs runs x fields, not runs^2.
std::size_t central_run(const std::vector<Flat>& scenes) {
  std::map<std::string, std::map<std::string, std::size_t>> occurrences;
  std::set<std::string> paths;
  for (const Flat& scene : scenes)
    for (const auto& [path, value] : scene) paths.insert(path);
  auto value_key = [](const Flat& scene, const std::string& path) {
    return scene.count(path) ? scene.at(path).dump() : std::string("<absent>");
  };
  for (const Flat& scene : scenes)
    for (const std::string& path : paths) ++occurrences[path][value_key(scene, path)];
  std::size_t best = 0, best_differences = std::numeric_limits<std::size_t>::max();
  for (std::size_t r = 0; r < scenes.size(); ++r) {
    std::size_t differences = 0;
    for (const std::string& path : paths)
      differences += scenes.size() - occurrences[path][value_key(scenes[r], path)];
    if (differences < best_differences) best = r, best_differences = differences;
  }
  return best;
}

// Numeric (or null) metrics of a summary, nested objects flattened, with the run-level numbers a report
// compares (wall time, throughput) and time_survived (the simulated time reached) when the run lacks it.
Json run_metrics(const Json& summary) {
  Flat leaves;
  flatten(summary.value("metrics", Json::object()), "", leaves);
  Json metrics = Json::object();
  for (const auto& [name, value] : leaves)
    if (value.is_number() || value.is_null()) metrics[name] = value;
  for (const char* name : {"wall_seconds", "particle_steps_per_second"})
    if (summary.contains(name)) metrics[name] = summary[name];
  if (!metrics.contains("time_survived") && summary.contains("time"))
    metrics["time_survived"] = summary["time"];
  return metrics;
}

std::optional<double> number(const Json& object, const std::string& key) {
  if (!object.contains(key) || !object[key].is_number()) return std::nullopt;
  return object[key].get<double>();
}

Json against_baseline(const Json& metrics, const Json& baseline) {
  Json diff = Json::object();
  for (const auto& [name, value] : metrics.items()) {
    const auto mine = number(metrics, name), theirs = number(baseline, name);
    if (!mine || !theirs) continue;
    const double difference = *mine - *theirs;
    const Better better = metric_info(name).better;
    Json verdict = nullptr;
    if (difference == 0.0)
      verdict = "same";
    else if (better != Better::none)
      verdict = (difference < 0.0) == (better == Better::lower) ? "better" : "worse";
    diff[name] = {{"value", *mine},
                  {"baseline", *theirs},
                  {"difference", difference},
                  {"relative", *theirs != 0.0 ? Json(difference / std::abs(*theirs)) : Json(nullptr)},
                  {"verdict", verdict}};
  }
  return diff;
}

// The runs not dominated in (wall time, error), both lower being better, among the survivors that have both.
Json pareto_set(const Json& runs, const std::string& metric) {
  struct Point {
    std::string run;
    double wall, error;
  };
  std::vector<Point> points;
  for (const Json& run : runs) {
    const auto wall = number(run["metrics"], "wall_seconds"), error = number(run["metrics"], metric);
    if (run["survived"].get<bool>() && wall && error) points.push_back({run["name"], *wall, *error});
  }
  std::sort(points.begin(), points.end(), [](const Point& a, const Point& b) {
    return std::tie(a.wall, a.error, a.run) < std::tie(b.wall, b.error, b.run);
  });
  Json set = Json::array();
  for (const Point& p : points) {
    const bool dominated = std::any_of(points.begin(), points.end(), [&](const Point& q) {
      return q.wall <= p.wall && q.error <= p.error && (q.wall < p.wall || q.error < p.error);
    });
    if (!dominated) set.push_back({{"run", p.run}, {"wall_seconds", p.wall}, {metric, p.error}});
  }
  return set;
}

// The order of report.md: survivors first, then by the primary error (missing last), then by wall time.
Json ranking(const Json& runs, const Json& primary) {
  std::vector<const Json*> order;
  for (const Json& run : runs) order.push_back(&run);
  auto key = [&](const Json* run) {
    const auto error = primary.is_null() ? std::nullopt : number((*run)["metrics"], primary);
    const auto wall = number((*run)["metrics"], "wall_seconds");
    return std::make_tuple(!(*run)["survived"].get<bool>(), !error, error.value_or(0.0), !wall,
                           wall.value_or(0.0), (*run)["name"].get<std::string>());
  };
  std::stable_sort(order.begin(), order.end(), [&](const Json* a, const Json* b) { return key(a) < key(b); });
  Json names = Json::array();
  for (const Json* run : order) names.push_back((*run)["name"]);
  return names;
}

Json first_kick_brief(const Json& kick) {
  if (kick.is_null()) return nullptr;
  Json brief = {{"step", kick["step"]}, {"time", kick["time"]}};
  if (kick.contains("region")) {
    const Json& region = kick["region"];
    for (const char* key : {"centroid", "box", "particle_count"})
      if (region.contains(key)) brief[key] = region[key];
  }
  if (kick.contains("hallmark")) brief["hallmark"] = kick["hallmark"];
  return brief;
}

std::string format_value(const Json& value) {
  if (value.is_null()) return "-";
  if (value.is_number()) return fmt::format("{:.4g}", value.get<double>());
  if (value.is_string()) return value.get<std::string>();
  return value.dump();
}

// A variant as the --set arguments that make it from the baseline.
std::string variant_text(const Json& variant) {
  if (variant.empty()) return "(the baseline's)";
  std::string text;
  for (const auto& [path, value] : variant.items())
    text += fmt::format("{}{}={}", text.empty() ? "" : " ", path,
                        value.is_string() ? value.get<std::string>() : value.dump());
  return text;
}

// `path` from `base`, both made absolute first: one relative and one absolute path have no lexical relation.
std::string relative_to(const std::filesystem::path& path, const std::filesystem::path& base) {
  std::filesystem::path normal = std::filesystem::absolute(path).lexically_normal();
  if (!normal.has_filename()) normal = normal.parent_path();  // "DIR/" as given: no trailing slash in links
  return normal.lexically_proximate(std::filesystem::absolute(base).lexically_normal()).generic_string();
}

std::string utc_timestamp() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return text;
}

// The run the others are measured against, and the rule that chose it (report.json's "baseline").
struct Baseline {
  std::size_t index;
  std::string rule;
};

// The run named `requested` (--baseline) or, when none is, the central run. Throws ReportInputError, naming
// the runs, when no run has the requested name.
Baseline choose_baseline(const std::vector<RunFolder>& runs, const std::vector<Flat>& scenes,
                         const std::string& requested) {
  Baseline chosen{
      central_run(scenes),
      "default: the run whose resolved scene differs least from the others, first by name on a tie"};
  if (requested.empty()) return chosen;
  const auto it =
      std::find_if(runs.begin(), runs.end(), [&](const RunFolder& run) { return run.name == requested; });
  if (it == runs.end()) {
    std::string names;
    for (const RunFolder& run : runs) names += (names.empty() ? "" : ", ") + run.name;
    throw ReportInputError(fmt::format("--baseline {}: no such run (the runs: {})", requested, names));
  }
  return {static_cast<std::size_t>(it - runs.begin()), "given (--baseline)"};
}

// A run's entry in report.json's "runs": where it is, how far it got (it survived when it completed the
// scene's end_time), its first kick, its variant and metrics, and the metrics against the baseline's
// (none for the baseline itself).
Json run_entry(const RunFolder& run, const Flat& scene, const Flat& base_scene, bool is_baseline,
               const Json& baseline_metrics, const std::filesystem::path& out_dir) {
  const Json& s = run.summary;
  const double end_time = s["scene"].value("end_time", 0.0), time = s.value("time", 0.0);
  const std::string status = s.value("status", "unknown");
  Json metrics = run_metrics(s);
  Json entry = {
      {"name", run.name},
      {"dir", relative_to(run.dir, out_dir)},
      {"case", s.value("case", "")},
      {"status", status},
      {"survived", status == "completed" && time >= end_time * (1.0 - 1e-9)},
      {"end_time", end_time},
      {"steps", s.value("steps", 0)},
      {"cell_size", s["scene"]["domain"].value("cell_size", 0.0)},
      {"first_kick", first_kick_brief(s.value("first_kick", Json(nullptr)))},
      {"variant", variant_against(scene, base_scene)},
      {"metrics", metrics},
      {"against_baseline", is_baseline ? Json::object() : against_baseline(metrics, baseline_metrics)}};
  if (s.contains("reason")) entry["reason"] = s["reason"];
  return entry;
}

// Every run's entry, in the order of `runs`.
Json run_entries(const std::vector<RunFolder>& runs, const std::vector<Flat>& scenes, std::size_t base,
                 const std::filesystem::path& out_dir) {
  const Json baseline_metrics = run_metrics(runs[base].summary);
  Json entries = Json::array();
  for (std::size_t r = 0; r < runs.size(); ++r)
    entries.push_back(run_entry(runs[r], scenes[r], scenes[base], r == base, baseline_metrics, out_dir));
  return entries;
}

// The metrics any run has, by name.
std::set<std::string> metric_names(const Json& entries) {
  std::set<std::string> names;
  for (const Json& run : entries)
    for (const auto& [name, value] : run["metrics"].items()) names.insert(name);
  return names;
}

// report.json's "metrics": for each metric, which way is better, its unit, whether it is an error, and what
// it means (reports/metric_table.h).
Json metric_descriptions(const std::set<std::string>& names) {
  Json table = Json::object();
  for (const std::string& name : names) {
    const MetricInfo info = metric_info(name);
    table[name] = {{"better", to_string(info.better)},
                   {"unit", info.unit},
                   {"error", info.is_error},
                   {"meaning", info.meaning}};
  }
  return table;
}

// The names among `names` that measure an error, in order.
Json error_metrics(const std::set<std::string>& names) {
  Json errors = Json::array();
  for (const std::string& name : names)
    if (metric_info(name).is_error) errors.push_back(name);
  return errors;
}

bool every_run_has(const Json& entries, const std::string& metric) {
  return std::all_of(entries.begin(), entries.end(),
                     [&](const Json& run) { return number(run["metrics"], metric).has_value(); });
}

bool some_run_has(const Json& entries, const std::string& metric) {
  return std::any_of(entries.begin(), entries.end(),
                     [&](const Json& run) { return number(run["metrics"], metric).has_value(); });
}

// The error that ranks the runs: a case's own reference (experiment or analysis) when every run has it, as
// it is what the case is there to measure; else the first general error some run has; else the first
// error metric some run has; null when there is none.
Json primary_error(const Json& entries, const Json& errors) {
  for (const char* reference : {"surge_front_error", "oscillation_period_error"})
    if (every_run_has(entries, reference)) return reference;
  for (const char* preferred : {"hydrostatic_error_late", "energy_budget_error", "checkerboard_index_late"})
    if (some_run_has(entries, preferred)) return preferred;
  for (const Json& name : errors)
    if (some_run_has(entries, name)) return name;
  return nullptr;
}

// report.json's "pareto": the Pareto set of wall time against each error.
Json pareto_sets(const Json& entries, const Json& errors) {
  Json pareto = Json::object();
  for (const Json& name : errors) pareto[name.get<std::string>()] = pareto_set(entries, name);
  return pareto;
}

// The names of the runs that survived the full duration, in order.
Json survivor_names(const Json& entries) {
  Json survived = Json::array();
  for (const Json& run : entries)
    if (run["survived"].get<bool>()) survived.push_back(run["name"]);
  return survived;
}

// The runs (indices) grouped by their scene without the cell size: the runs of one variant at every
// resolution it was run at.
std::map<std::string, std::vector<std::size_t>> runs_by_variant_apart_from_resolution(
    const std::vector<Flat>& scenes) {
  std::map<std::string, std::vector<std::size_t>> by_variant;
  for (std::size_t r = 0; r < scenes.size(); ++r) {
    Flat without_resolution = scenes[r];
    without_resolution.erase("domain.cell_size");
    by_variant[Json(without_resolution).dump()].push_back(r);
  }
  return by_variant;
}

// `members` from the coarsest cell to the finest, by name within one cell size.
std::vector<std::size_t> coarsest_first(const Json& entries, std::vector<std::size_t> members) {
  std::sort(members.begin(), members.end(), [&](std::size_t a, std::size_t b) {
    return std::make_pair(-entries[a]["cell_size"].get<double>(), entries[a]["name"].get<std::string>()) <
           std::make_pair(-entries[b]["cell_size"].get<double>(), entries[b]["name"].get<std::string>());
  });
  return members;
}

// A run as a point of its variant's resolution series: its cell size, survival, wall time and every error.
Json resolution_point(const Json& run, const Json& errors) {
  Json point = {{"run", run["name"]},
                {"cell_size", run["cell_size"]},
                {"survived", run["survived"]},
                {"wall_seconds", run["metrics"].value("wall_seconds", Json(nullptr))}};
  for (const Json& name : errors) point[name.get<std::string>()] = run["metrics"].value(name, Json(nullptr));
  return point;
}

// report.json's "resolutions": each variant run at two cell sizes or more, as its fields against the
// baseline (the cell size aside) and its runs coarsest first; the variants by the name of their first run.
Json resolution_series(const std::vector<Flat>& scenes, const Json& entries, const Json& errors,
                       std::size_t base) {
  Json resolutions = Json::array();
  for (const auto& [key, members] : runs_by_variant_apart_from_resolution(scenes)) {
    std::set<double> sizes;
    for (std::size_t r : members) sizes.insert(entries[r]["cell_size"].get<double>());
    if (sizes.size() < 2) continue;
    const std::vector<std::size_t> ordered = coarsest_first(entries, members);
    Json points = Json::array();
    for (std::size_t r : ordered) points.push_back(resolution_point(entries[r], errors));
    resolutions.push_back(
        {{"variant", variant_against(scenes[ordered.front()], scenes[base], {"domain.cell_size"})},
         {"points", points}});
  }
  std::sort(resolutions.begin(), resolutions.end(), [](const Json& a, const Json& b) {
    return a["points"][0]["run"].get<std::string>() < b["points"][0]["run"].get<std::string>();
  });
  return resolutions;
}

// The parts of report.md, each a string of whole lines.

// The report's runs by name.
using RunsByName = std::map<std::string, const Json*>;

RunsByName runs_by_name(const Json& report) {
  RunsByName runs;
  for (const Json& run : report["runs"]) runs[run["name"]] = &run;
  return runs;
}

// " (unit)" after a metric's name in a table's heading; nothing for a metric without one or of unit 1.
std::string unit_suffix(const Json& report, const std::string& metric) {
  const std::string u =
      report["metrics"].contains(metric) ? report["metrics"][metric]["unit"].get<std::string>() : "";
  return u.empty() || u == "1" ? std::string() : " (" + u + ")";
}

// The title, and what the report covers: how many runs, the baseline and its rule, when and by what.
std::string markdown_heading(const Json& report) {
  std::string md = "# kickscope report\n\n";
  md += fmt::format("{} runs; baseline `{}` ({}). Generated {} by kickscope {}, report format {} v{}.\n\n",
                    report["runs"].size(), report["baseline"]["run"].get<std::string>(),
                    report["baseline"]["rule"].get<std::string>(), report.value("generated_at", "-"),
                    report["kickscope_version"].get<std::string>(), report["format"].get<std::string>(),
                    report["version"].get<int>());
  return md;
}

// "## Runs" up to its table's first row: the order of the rows, and the columns (each error with its unit).
std::string runs_table_heading(const Json& report) {
  const Json& errors = report["error_metrics"];
  std::string md = fmt::format(
      "## Runs\n\nSurvivors of the full duration first, then {}by wall time. A variant is written "
      "as the `--set` fields that differ from the baseline.\n\n",
      report["primary_error"].is_null()
          ? std::string()
          : "by `" + report["primary_error"].get<std::string>() + "` (lower first), then ");
  md += "| run | variant | status | survived | time survived (s) | first kick |";
  for (const Json& e : errors) md += fmt::format(" {}{} |", e.get<std::string>(), unit_suffix(report, e));
  md += " wall (s) | M particle-steps/s | pictures |\n|---|---|---|---|---|---|";
  for (std::size_t i = 0; i < errors.size(); ++i) md += "---|";
  md += "---|---|---|\n";
  return md;
}

// The links to a run's pictures, by label; empty when it has none.
std::string picture_links(const Json& run) {
  std::string pictures;
  const Json links = run.value("pictures", Json::object());  // named: items() would outlive a temporary
  for (const auto& [label, link] : links.items())
    pictures += fmt::format("{}[{}]({})", pictures.empty() ? "" : " ", label, link.get<std::string>());
  return pictures;
}

// A run's row of the runs table: its variant, status, survival and first kick, each error, its wall time and
// throughput, and its pictures.
std::string run_row(const std::string& name, const Json& run, const Json& errors) {
  const Json& m = run["metrics"];
  const Json& kick = run["first_kick"];
  const std::string pictures = picture_links(run);
  std::string md = fmt::format(
      "| {} | {} | {} | {} | {} | {} |", name, variant_text(run["variant"]), run["status"].get<std::string>(),
      run["survived"].get<bool>() ? "yes" : "no", format_value(m.value("time_survived", Json(nullptr))),
      kick.is_null()
          ? "none"
          : fmt::format("t = {:.4g} s (step {})", kick["time"].get<double>(), kick["step"].get<long long>()));
  for (const Json& e : errors) md += fmt::format(" {} |", format_value(m.value(e, Json(nullptr))));
  const auto rate = m.value("particle_steps_per_second", Json(nullptr));
  md += fmt::format(" {} | {} | {} |\n", format_value(m.value("wall_seconds", Json(nullptr))),
                    rate.is_number() ? fmt::format("{:.3g}", rate.get<double>() / 1e6) : "-",
                    pictures.empty() ? "-" : pictures);
  return md;
}

// "## Runs": every run, in the ranking's order.
std::string runs_table(const Json& report, const RunsByName& runs) {
  std::string md = runs_table_heading(report);
  for (const Json& name : report["ranking"])
    md += run_row(name.get<std::string>(), *runs.at(name), report["error_metrics"]);
  return md;
}

// One cell of the table against the baseline: the value, and its change relative to the baseline's with
// the verdict; "-" when the run or the baseline lacks the metric.
std::string baseline_cell(const Json& diff, const std::string& metric) {
  if (!diff.contains(metric)) return " - |";
  const Json& d = diff[metric];
  if (d["verdict"] == "same") return fmt::format(" {} (same) |", format_value(d["value"]));
  return fmt::format(
      " {} ({}{}) |", format_value(d["value"]),
      d["relative"].is_null() ? "" : fmt::format("{:+.1f} %", 100.0 * d["relative"].get<double>()),
      d["verdict"].is_null() ? "" : ", " + d["verdict"].get<std::string>());
}

// "## Against the baseline": each error, the time survived and the wall time of every run but the baseline.
std::string baseline_table(const Json& report, const RunsByName& runs) {
  Json compared = report["error_metrics"];
  compared.push_back("time_survived");
  compared.push_back("wall_seconds");
  std::string md =
      "\n## Against the baseline\n\n"
      "Each error, the time survived and the wall time as value (change relative to the baseline).\n\n";
  md += "| run |";
  for (const Json& metric : compared) md += fmt::format(" {} |", metric.get<std::string>());
  md += "\n|---|";
  for (std::size_t i = 0; i < compared.size(); ++i) md += "---|";
  md += "\n";
  for (const Json& name : report["ranking"]) {
    const Json& diff = (*runs.at(name))["against_baseline"];
    if (diff.empty()) continue;
    md += "| " + name.get<std::string>() + " |";
    for (const Json& metric : compared) md += baseline_cell(diff, metric);
    md += "\n";
  }
  return md;
}

// "## Survived the full duration": the survivors' names, or none.
std::string survivors_section(const Json& report) {
  std::string survivors;
  for (const Json& name : report["survived"])
    survivors += (survivors.empty() ? "" : ", ") + name.get<std::string>();
  return "\n## Survived the full duration\n\n" + (survivors.empty() ? std::string("none") : survivors) + "\n";
}

// "## Pareto sets": for each error, the runs of its Pareto set with their wall time and error.
std::string pareto_section(const Json& report) {
  std::string md =
      "\n## Pareto sets: wall time against each error\n\nAmong the survivors, the runs no other run beats in "
      "both wall time and the error, fastest first.\n\n";
  if (report["pareto"].empty()) md += "No error metric in these runs' summaries.\n";
  for (const auto& [metric, set] : report["pareto"].items()) {
    std::string members;
    for (const Json& p : set)
      members += fmt::format("{}`{}` ({} s, {})", members.empty() ? "" : ", ", p["run"].get<std::string>(),
                             format_value(p["wall_seconds"]), format_value(p[metric]));
    md += fmt::format("- **{}**: {}\n", metric, members.empty() ? "no survivor has it" : members);
  }
  return md;
}

// A variant's resolution series as a table: a row per cell size, coarsest first.
std::string resolution_table(const Json& group, const Json& errors) {
  std::string md = fmt::format("Variant {}:\n\n| cell size (m) | run | survived | wall (s) |",
                               variant_text(group["variant"]));
  for (const Json& e : errors) md += fmt::format(" {} |", e.get<std::string>());
  md += "\n|---|---|---|---|";
  for (std::size_t i = 0; i < errors.size(); ++i) md += "---|";
  md += "\n";
  for (const Json& p : group["points"]) {
    md += fmt::format("| {} | {} | {} | {} |", format_value(p["cell_size"]), p["run"].get<std::string>(),
                      p["survived"].get<bool>() ? "yes" : "no", format_value(p["wall_seconds"]));
    for (const Json& e : errors)
      md += fmt::format(" {} |", format_value(p.value(e.get<std::string>(), Json(nullptr))));
    md += "\n";
  }
  return md + "\n";
}

// "## Speed against error across resolutions": a table per variant run at several cell sizes.
std::string resolutions_section(const Json& report) {
  std::string md = "\n## Speed against error across resolutions\n\n";
  if (report["resolutions"].empty()) md += "No variant was run at more than one `domain.cell_size`.\n";
  for (const Json& group : report["resolutions"]) md += resolution_table(group, report["error_metrics"]);
  return md;
}

}  // namespace

Json build_report(const std::vector<RunFolder>& runs, const ReportOptions& options,
                  const std::filesystem::path& out_dir) {
  if (runs.empty()) throw ReportInputError("no runs to compare");
  std::vector<Flat> scenes;
  for (const RunFolder& run : runs) scenes.push_back(scene_fields(run));
  const Baseline baseline = choose_baseline(runs, scenes, options.baseline);
  const Json entries = run_entries(runs, scenes, baseline.index, out_dir);
  const std::set<std::string> metrics = metric_names(entries);
  const Json errors = error_metrics(metrics);
  const Json primary = primary_error(entries, errors);
  return {{"format", "kickscope-report"},
          {"version", kReportVersion},
          {"kickscope_version", KICKSCOPE_VERSION},
          {"baseline", {{"run", runs[baseline.index].name}, {"rule", baseline.rule}}},
          {"metrics", metric_descriptions(metrics)},
          {"error_metrics", errors},
          {"primary_error", primary},
          {"ranking", ranking(entries, primary)},
          {"runs", entries},
          {"survived", survivor_names(entries)},
          {"pareto", pareto_sets(entries, errors)},
          {"resolutions", resolution_series(scenes, entries, errors, baseline.index)}};
}

std::string report_markdown(const Json& report) {
  const RunsByName runs = runs_by_name(report);
  std::string md = markdown_heading(report) + runs_table(report, runs) + baseline_table(report, runs) +
                   survivors_section(report) + pareto_section(report) + resolutions_section(report);
  if (report.contains("plots") && report["plots"].contains("speed_error"))
    md += fmt::format("\n![speed against error]({})\n", report["plots"]["speed_error"].get<std::string>());
  return md;
}

Json write_report(const std::vector<std::filesystem::path>& run_dirs, const std::filesystem::path& out_dir,
                  const ReportOptions& options) {
  const std::vector<RunFolder> runs = load_run_folders(run_dirs);
  Json report = build_report(runs, options, out_dir);
  // Pictures `kickscope render` made of a run, linked from the tables. The link is resolved lexically:
  // out_dir need not exist yet, and "OUT/../run" does not resolve through a missing OUT.
  for (Json& run : report["runs"]) {
    for (const auto& [label, file] : kRunPictures) {
      const std::string link = run["dir"].get<std::string>() + "/" + file;
      if (std::filesystem::exists((out_dir / link).lexically_normal())) run["pictures"][label] = link;
    }
    if (run["first_kick"].is_object()) {
      const std::string dir = run["dir"].get<std::string>();
      if (const auto picture = first_kick_picture((out_dir / dir / "render").lexically_normal(),
                                                  run["first_kick"]["step"].get<std::int64_t>()))
        run["pictures"]["first_kick"] = dir + "/render/" + *picture;
    }
  }
  if (options.plots) report["plots"] = {{"speed_error", "speed_error.png"}};
  report["generated_at"] = utc_timestamp();
  std::filesystem::create_directories(out_dir);
  write_json_file(out_dir / "report.json", report);
  const std::filesystem::path md_file = out_dir / "report.md";
  std::ofstream md(md_file, std::ios::trunc);
  md << report_markdown(report);
  md.close();
  if (!md) throw IoError("cannot write " + md_file.string());
  const std::filesystem::path html_file = out_dir / "report.html";
  std::ofstream html(html_file, std::ios::trunc);
  html << report_html(report);
  html.close();
  if (!html) throw IoError("cannot write " + html_file.string());
  if (options.plots)
    run_plot_script("speed_error.py",
                    {(out_dir / "report.json").string(), (out_dir / "speed_error.png").string()});
  return report;
}

}  // namespace ks
