// Throughput benchmark (not a test): particle-steps per second of the engine alone (no series, frames or
// probes) on the reference case, per variant, on 1 and 2 threads, as the median of several repeats, and
// the memory the particles and the grid take.
//   build/bin/kickscope_bench [--steps N] [--repeats R] [--set a.b=v ...] [--only TEXT]
#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <string>
#include <vector>

#include "bench_options.h"
#include "scene/scene.h"
#include "stepper/simulation.h"

namespace {

struct Variant {
  std::string name;
  std::vector<std::string> overrides;
};

double particle_steps_per_second(const ks::Scene& scene, int threads, int warmup, int steps) {
  omp_set_num_threads(threads);
  ks::Simulation<2> sim(scene);
  auto running = [&] { return sim.measures().blow_up_reason.empty() && !sim.reached_end_time(); };
  for (int s = 0; s < warmup && running(); ++s) sim.step();
  const auto start = std::chrono::steady_clock::now();
  int taken = 0;
  for (; taken < steps && running(); ++taken) sim.step();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return static_cast<double>(sim.particles().size()) * taken / seconds;
}

}  // namespace

int main(int argc, char** argv) {
  const ks_bench::Options options = ks_bench::parse_options(argc, argv, 1000);
  const int steps = options.steps, repeats = options.repeats;
  const std::vector<std::string>& extra = options.overrides;
  const std::vector<Variant> variants = {
      {"bspline2 apic usl J (default)", {}},
      {"bspline2 apic usl J inviscid", {"materials.water.viscosity=0"}},
      {"bspline2 flip usl J", {"solver.transfer=flip"}},
      {"bspline2 pic usl J", {"solver.transfer=pic"}},
      {"bspline2 xpic(2) usl J", {"solver.transfer=xpic"}},
      {"bspline3 apic usl J", {"solver.kernel=bspline3"}},
      {"linear apic usl J", {"solver.kernel=linear"}},
      {"gimp flip usl J", {"solver.kernel=gimp", "solver.transfer=flip"}},
      {"bspline2 apic musl J", {"solver.scheme=musl"}},
      {"bspline2 apic usf F", {"solver.scheme=usf", "solver.deformation=F"}},
      {"bspline2 apic usl cell_J", {"solver.stabilization=cell_J"}},
      {"bspline2 apic usl pressure_smoothing", {"solver.stabilization=pressure_smoothing"}},
  };
  fmt::print(
      "kickscope throughput, reference case (cases/dam_break.json), {} steps after 100 warm-up, median of "
      "{}\n",
      steps, repeats);
  fmt::print("{:<40} {:>14} {:>14} {:>8} {:>10}\n", "variant", "1 thread M/s", "2 threads M/s", "speedup",
             "B/particle");
  for (const Variant& variant : variants) {
    if (variant.name.find(options.only) == std::string::npos) continue;
    std::vector<std::string> overrides = variant.overrides;
    overrides.insert(overrides.end(), extra.begin(), extra.end());
    const ks::Scene scene =
        ks::load_scene(std::string(KICKSCOPE_SOURCE_DIR) + "/cases/dam_break.json", overrides);
    std::vector<double> one, two;
    for (int r = 0; r < repeats; ++r) {
      one.push_back(particle_steps_per_second(scene, 1, 100, steps));
      two.push_back(particle_steps_per_second(scene, 2, 100, steps));
    }
    const ks::Simulation<2> sim(scene);
    const ks::MemoryUse memory = sim.memory_use();
    fmt::print("{:<40} {:>14.2f} {:>14.2f} {:>8.2f} {:>10.0f}\n", variant.name, ks_bench::median(one) / 1e6,
               ks_bench::median(two) / 1e6, ks_bench::median(two) / ks_bench::median(one),
               static_cast<double>(memory.particle_bytes) / sim.particles().size());
  }
  const ks::Simulation<2> sim(ks::load_scene(std::string(KICKSCOPE_SOURCE_DIR) + "/cases/dam_break.json"));
  fmt::print("grid: {} nodes, {:.2f} MB\n", sim.grid().node_count(), sim.memory_use().grid_bytes / 1e6);
}
