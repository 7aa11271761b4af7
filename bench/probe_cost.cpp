// Probe cost benchmark (not a test): what the default probe set and each probe add to the wall time of the
// reference case (the target is at most 10 %, bench/README.md).
//   build/bin/kickscope_probe_bench [--steps N] [--repeats R] [--set a.b=v ...]
//     wall time per step over N steps, with no probes, the default set, and each probe alone, on 1 and 2
//     threads (median of R repeats);
//   build/bin/kickscope_probe_bench --full [--repeats R] [--set a.b=v ...]
//     1 s of the reference case as `kickscope run` does it (probes, series every step, frames,
//     checkpoints) against the lean run (no probes, frames or checkpoints, a row every 1000 steps),
//     alternating, on 1 and 2 threads: the median wall seconds of R runs each, their ratio, and where the
//     full run's time went (summary.json's wall_seconds_by_part).
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "bench_options.h"
#include "engine/scene/scene.h"
#include "engine/simulation/simulation.h"
#include "probes/probe_set.h"
#include "run/run_case.h"

namespace {

// Microseconds per step over `steps` steps after `warmup` steps.
double step_microseconds(const ks::Scene& scene, int threads, int warmup, int steps) {
  omp_set_num_threads(threads);
  ks::Simulation<2> sim(scene);
  std::unique_ptr<ks::ProbeSet<2>> probes;
  if (scene.probes.enabled) {
    probes = std::make_unique<ks::ProbeSet<2>>(scene, sim);
    sim.set_observer(probes.get(), probes->needs());
  }
  for (int s = 0; s < warmup; ++s) sim.step();
  const auto start = std::chrono::steady_clock::now();
  for (int s = 0; s < steps; ++s) sim.step();
  return 1e6 * std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() / steps;
}

// Median of each part of wall_seconds_by_part over `runs` (the probes by name flattened as probe.NAME).
std::map<std::string, double> median_parts(const std::vector<nlohmann::json>& runs) {
  std::map<std::string, std::vector<double>> values;
  for (const nlohmann::json& parts : runs)
    for (const auto& [part, seconds] : parts.items()) {
      if (seconds.is_object())
        for (const auto& [probe, probe_seconds] : seconds.items())
          values["probe." + probe].push_back(probe_seconds.get<double>());
      else
        values[part].push_back(seconds.get<double>());
    }
  std::map<std::string, double> medians;
  for (const auto& [part, list] : values) medians[part] = ks_bench::median(list);
  return medians;
}

int full_runs(const ks_bench::Options& options) {
  const std::string case_file = std::string(KICKSCOPE_SOURCE_DIR) + "/cases/dam_break.json";
  const std::filesystem::path out = std::filesystem::temp_directory_path() / "kickscope-probe-bench";
  // As users run it: the case's probes, series, frames and checkpoints. Lean: the engine alone, with a
  // sparse series.
  const std::vector<std::string> lean = {"probes.enabled=false", "output.frame_interval=0",
                                         "output.checkpoint_interval=0", "output.series_interval=1000"};
  std::vector<std::string> base = {"end_time=1"};
  base.insert(base.end(), options.overrides.begin(), options.overrides.end());
  fmt::print(
      "kickscope instrumentation cost: cases/dam_break.json{} as kickscope run does it (probes, series every "
      "step, frames, checkpoints) against the lean run ({}), alternated, median of {}\n",
      fmt::format("{}", fmt::join(base, " ")), fmt::join(lean, " "), options.repeats);
  for (const int threads : {1, 2}) {
    std::vector<double> lean_wall, full_wall;
    std::vector<nlohmann::json> parts;
    for (int r = 0; r < options.repeats; ++r)
      for (const bool full : {false, true}) {
        std::vector<std::string> overrides = base;
        if (!full) overrides.insert(overrides.end(), lean.begin(), lean.end());
        const ks::Scene scene = ks::load_scene(case_file, overrides);
        std::filesystem::remove_all(out);
        const nlohmann::json summary =
            ks::run_case(scene, {.out_dir = out, .case_name = case_file, .threads = threads}).summary;
        (full ? full_wall : lean_wall).push_back(summary["wall_seconds"]);
        if (full) parts.push_back(summary["wall_seconds_by_part"]);
      }
    const double l = ks_bench::median(lean_wall), f = ks_bench::median(full_wall);
    fmt::print(
        "\n{} thread(s): lean {:.2f} s, as run {:.2f} s: as run / lean speed {:.3f} ({:+.1f} % time)\n",
        threads, l, f, l / f, 100.0 * (f / l - 1.0));
    fmt::print("  {:<28} {:>9} {:>9}\n", "part of the run as run", "s", "of lean");
    for (const auto& [part, seconds] : median_parts(parts))
      fmt::print("  {:<28} {:>9.3f} {:>8.1f}%\n", part, seconds, 100.0 * seconds / l);
  }
  std::filesystem::remove_all(out);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const ks_bench::Options options = ks_bench::parse_options(argc, argv, 2000);
  if (options.full) return full_runs(options);
  const int steps = options.steps, repeats = options.repeats;
  const std::vector<std::string>& extra = options.overrides;
  const std::vector<std::string> probes = {"small_mass", "energy", "f_condition",    "grid_crossing", "J",
                                           "motion",     "cfl",    "pressure_noise", "kick"};
  std::vector<std::string> none;
  for (const std::string& p : probes) none.push_back("probes." + p + ".enabled=false");
  struct Variant {
    std::string name;
    std::vector<std::string> overrides;
  };
  std::vector<Variant> variants = {{"no probes (engine alone)", {"probes.enabled=false"}},
                                   {"default probe set + kick detector", {}},
                                   {"default + f_condition (tracks F)", {"probes.f_condition.enabled=true"}},
                                   {"scan + integrity only", none}};
  for (const std::string& p : probes) {
    std::vector<std::string> only = none;
    std::erase(only, "probes." + p + ".enabled=false");
    if (p == "f_condition") only.push_back("probes.f_condition.enabled=true");
    variants.push_back({"scan + integrity + " + p, only});
  }
  fmt::print(
      "kickscope probe cost, reference case (cases/dam_break.json), {} steps after 200 warm-up, median of "
      "{}\n",
      steps, repeats);
  fmt::print("{:<44} {:>12} {:>8} {:>12} {:>8}\n", "probes", "1 thread us", "cost", "2 threads us", "cost");
  double base1 = 0.0, base2 = 0.0;
  for (const Variant& variant : variants) {
    std::vector<std::string> overrides = variant.overrides;
    overrides.insert(overrides.end(), extra.begin(), extra.end());
    const ks::Scene scene =
        ks::load_scene(std::string(KICKSCOPE_SOURCE_DIR) + "/cases/dam_break.json", overrides);
    std::vector<double> one, two;
    for (int r = 0; r < repeats; ++r) {
      one.push_back(step_microseconds(scene, 1, 200, steps));
      two.push_back(step_microseconds(scene, 2, 200, steps));
    }
    const double t1 = ks_bench::median(one), t2 = ks_bench::median(two);
    if (base1 == 0.0) base1 = t1, base2 = t2;
    fmt::print("{:<44} {:>12.1f} {:>+7.1f}% {:>12.1f} {:>+7.1f}%\n", variant.name, t1,
               100.0 * (t1 / base1 - 1.0), t2, 100.0 * (t2 / base2 - 1.0));
  }
}
