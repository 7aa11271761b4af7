// Throughput benchmark (not a test): particle-steps per second of the engine alone (no series, frames or
// probes) on the reference case, per variant, on 1 and 2 threads, and the memory the particles and the
// grid take. Each variant runs one simulation in windows of N steps that alternate between 1 and 2
// threads, so both see the same moments of a noisy machine: the figures are medians over the windows, the
// speedup the median of the windows' ratios. The default variant's windows alternate with those of the
// gradient-form yardstick (bench/plain_loop.h), the MLS-MPM variant's with those of the MLS yardstick, one
// copy and two side by side, for ratios that carry over to a quiet machine.
//   build/bin/kickscope_bench [--steps N] [--repeats R] [--set a.b=v ...] [--only TEXT] [--one-thread]
#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "bench_options.h"
#include "engine/executor/cross_core.h"
#include "engine/scene/scene.h"
#include "engine/simulation/simulation.h"
#include "plain_loop.h"

namespace {

struct Variant {
  std::string name;
  std::vector<std::string> overrides;
  std::optional<ks_bench::PlainForm> yardstick = {};  // the plain loop whose windows alternate with its own
};

// A yardstick's windows and the variant's ratios to them.
struct YardstickFigures {
  std::vector<double> one, two, to_one, to_two;
};

constexpr int warmup_steps = 100;

// One variant's simulation, stepped window by window; started afresh should the run end.
class Windows {
 public:
  explicit Windows(const ks::Scene& scene) : scene_(scene) { restart(); }

  // Particle-steps per second over the next `steps` steps on `threads` threads.
  double next(int threads, int steps) {
    omp_set_num_threads(threads);
    if (!running()) restart();
    const auto start = std::chrono::steady_clock::now();
    int taken = 0;
    for (; taken < steps && running(); ++taken) sim_->step();
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return static_cast<double>(sim_->particles().size()) * taken / seconds;
  }

 private:
  bool running() const { return sim_->measures().blow_up_reason.empty() && !sim_->reached_end_time(); }
  void restart() {
    sim_.emplace(scene_);
    for (int s = 0; s < warmup_steps && running(); ++s) sim_->step();
  }

  const ks::Scene& scene_;
  std::optional<ks::Simulation<2>> sim_;
};

}  // namespace

int main(int argc, char** argv) {
  const ks_bench::Options options = ks_bench::parse_options(argc, argv, 300, 11);
  const int steps = options.steps, repeats = options.repeats;
  const std::vector<std::string>& extra = options.overrides;
  const std::vector<Variant> variants = {
      {"bspline2 apic usl J (default)", {}, ks_bench::PlainForm::gradient},
      {"bspline2 apic usl J MLS-MPM", {"solver.force=mls"}, ks_bench::PlainForm::mls},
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
      "kickscope throughput, reference case (cases/dam_break.json), windows of {} steps after {} warm-up, "
      "{} per thread count, medians\n",
      steps, warmup_steps, repeats);
  fmt::print("{:<40} {:>14} {:>14} {:>8} {:>10}\n", "variant", "1 thread M/s", "2 threads M/s", "speedup",
             "B/particle");
  const ks::Scene reference =
      ks::load_scene(std::string(KICKSCOPE_SOURCE_DIR) + "/cases/dam_break.json", extra);
  std::map<ks_bench::PlainForm, YardstickFigures> figures;
  std::vector<double> round_trips;
  for (const Variant& variant : variants) {
    if (variant.name.find(options.only) == std::string::npos) continue;
    std::vector<std::string> overrides = variant.overrides;
    overrides.insert(overrides.end(), extra.begin(), extra.end());
    const ks::Scene scene =
        ks::load_scene(std::string(KICKSCOPE_SOURCE_DIR) + "/cases/dam_break.json", overrides);
    Windows windows(scene);
    std::vector<ks_bench::PlainLoop> yardstick;
    if (variant.yardstick) {
      yardstick.assign(2, ks_bench::PlainLoop(reference, *variant.yardstick));
      ks_bench::plain_loop_window(yardstick, 2, warmup_steps);
    }
    std::vector<double> one, two, speedup;
    for (int r = 0; r < repeats; ++r) {
      // Alternating which thread count goes first, so that neither always follows the other.
      double first = 0.0, second = 0.0;
      if (options.one_thread) {
        first = windows.next(1, steps);
      } else if (r % 2 == 0) {
        first = windows.next(1, steps), second = windows.next(2, steps);
      } else {
        second = windows.next(2, steps), first = windows.next(1, steps);
      }
      one.push_back(first);
      if (!options.one_thread) {
        two.push_back(second), speedup.push_back(second / first);
        round_trips.push_back(ks::team_round_trip_ns(20000, 1.0));
      }
      if (!variant.yardstick) continue;
      YardstickFigures& yard = figures[*variant.yardstick];
      yard.one.push_back(ks_bench::plain_loop_window(yardstick, 1, steps));
      yard.to_one.push_back(first / yard.one.back());
      if (options.one_thread) continue;
      yard.two.push_back(ks_bench::plain_loop_window(yardstick, 2, steps));
      yard.to_two.push_back(second / yard.two.back());
    }
    const ks::Simulation<2> sim(scene);
    const double bytes_per_particle =
        static_cast<double>(sim.memory_use().particle_bytes) / sim.particles().size();
    if (options.one_thread)
      fmt::print("{:<40} {:>14.2f} {:>14} {:>8} {:>10.0f}\n", variant.name, ks_bench::median(one) / 1e6, "-",
                 "-", bytes_per_particle);
    else
      fmt::print("{:<40} {:>14.2f} {:>14.2f} {:>8.2f} {:>10.0f}\n", variant.name, ks_bench::median(one) / 1e6,
                 ks_bench::median(two) / 1e6, ks_bench::median(speedup), bytes_per_particle);
  }
  const ks::Simulation<2> sim(reference);
  fmt::print("grid: {} nodes, {:.2f} MB\n", sim.grid().node_count(), sim.memory_use().grid_bytes / 1e6);
  if (!round_trips.empty()) {
    const auto [low, high] = std::minmax_element(round_trips.begin(), round_trips.end());
    fmt::print(
        "cross-core round trip between the two threads (engine/executor/cross_core.h), after each window "
        "pair: "
        "median {:.0f} ns ({:.0f}..{:.0f})\n",
        ks_bench::median(round_trips), *low, *high);
  }
  for (const auto& [form, yard] : figures) {
    const bool mls = form == ks_bench::PlainForm::mls;
    fmt::print("{} (bench/plain_loop.h, a plain scalar loop of bspline2 apic J{}), in the {}'s windows: {:.2f} M/s",
               mls ? "MLS yardstick" : "yardstick", mls ? " with MLS-MPM's force" : "",
               mls ? "MLS-MPM variant" : "default", ks_bench::median(yard.one) / 1e6);
    if (!yard.two.empty()) fmt::print(", two copies side by side {:.2f} M/s", ks_bench::median(yard.two) / 1e6);
    fmt::print("\n{} / {}, window by window: 1 thread {:.2f}", mls ? "MLS-MPM variant" : "default",
               mls ? "MLS yardstick" : "yardstick", ks_bench::median(yard.to_one));
    if (!yard.to_two.empty()) fmt::print(", 2 threads / two copies {:.2f}", ks_bench::median(yard.to_two));
    fmt::print("\n");
  }
}
