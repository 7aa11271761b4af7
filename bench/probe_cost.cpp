// Probe cost benchmark (not a test): wall time per step of the reference case with no probes, with the
// default probe set and kick detector, and with each probe alone, on 1 and 2 threads (median of repeats).
// The target: the default set adds at most 10 % to the engine's time.
//   build/bin/kickscope_probe_bench [--steps N] [--repeats R] [--set a.b=v ...]
#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "bench_options.h"
#include "probes/probe_set.h"
#include "scene/scene.h"
#include "stepper/simulation.h"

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

}  // namespace

int main(int argc, char** argv) {
  const ks_bench::Options options = ks_bench::parse_options(argc, argv, 2000);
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
