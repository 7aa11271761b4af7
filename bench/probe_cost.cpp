// Probe cost benchmark (not a test): what the default probe set and each probe add to the wall time of the
// reference case (the target is at most 10 %, bench/README.md).
//   build/bin/kickscope_probe_bench [--steps N] [--repeats R] [--set a.b=v ...]
//     wall time per step over N steps, with no probes, the default set, and each probe alone, on 1 and 2
//     threads (median of R repeats);
//   build/bin/kickscope_probe_bench --full [--repeats R]
//     the whole reference case as `kickscope run` does it (series, events, frames), with and without
//     probes, alternating, on 1 and 2 threads (median wall seconds of R runs each).
#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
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

int full_runs(const ks_bench::Options& options) {
  const std::string case_file = std::string(KICKSCOPE_SOURCE_DIR) + "/cases/dam_break.json";
  const std::filesystem::path out = std::filesystem::temp_directory_path() / "kickscope-probe-bench";
  fmt::print(
      "kickscope probe cost, the whole reference case (cases/dam_break.json) as kickscope run does it, "
      "median of {}\n{:<10} {:>16} {:>18} {:>8}\n",
      options.repeats, "threads", "no probes, s", "default probes, s", "cost");
  for (const int threads : {1, 2}) {
    std::vector<double> bare, probed;
    for (int r = 0; r < options.repeats; ++r)
      for (const bool on : {false, true}) {
        std::vector<std::string> overrides = options.overrides;
        overrides.push_back(on ? "probes.enabled=true" : "probes.enabled=false");
        const ks::Scene scene = ks::load_scene(case_file, overrides);
        const double wall = ks::run_case(scene, {.out_dir = out, .case_name = case_file, .threads = threads})
                                .summary["wall_seconds"];
        (on ? probed : bare).push_back(wall);
      }
    const double b = ks_bench::median(bare), p = ks_bench::median(probed);
    fmt::print("{:<10} {:>16.2f} {:>18.2f} {:>+7.1f}%\n", threads, b, p, 100.0 * (p / b - 1.0));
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
