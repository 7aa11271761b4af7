// Stage-time benchmark (not a test): where a whole run of the reference case spends its wall time, stage
// by stage, for the scene's stage list (engine/schemes/scheme.h) with the --set values applied. Each stage
// runs on its own, a team stage in a parallel region of its own (the executor fuses consecutive team
// stages into one region; unfused, each pays its own fork and join, which the table counts in the stage).
// No probes, series or frames. Prints the steps, the mean and largest pressure-solve iterations under the
// implicit integrator, and per stage the seconds, the share of the run and the microseconds a step.
//   build/bin/kickscope_stage_bench [--set a.b=v ...] [--threads N]
#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <string>
#include <variant>
#include <vector>

#include "engine/executor/team_barrier.h"
#include "engine/scene/scene.h"
#include "engine/schemes/scheme.h"
#include "engine/simulation/model.h"
#include "engine/stages/measures.h"

namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> overrides;
  int threads = 2;
  for (int a = 1; a < argc; ++a) {
    if (!std::strcmp(argv[a], "--set") && a + 1 < argc)
      overrides.push_back(argv[++a]);
    else if (!std::strcmp(argv[a], "--threads") && a + 1 < argc)
      threads = std::stoi(argv[++a]);
  }
  omp_set_num_threads(threads);
  const ks::Scene scene = ks::load_scene(std::string(KICKSCOPE_SOURCE_DIR) + "/cases/dam_break.json", overrides);
  ks::Model<2> model(scene);
  const ks::StageList<2> list = ks::scheme_stages(model);
  ks::refresh_measures(model);

  struct Timed {
    std::string name;
    double seconds = 0.0;
  };
  std::vector<Timed> timed;
  for (const auto& entry : list.entries())
    if (const auto* stage = std::get_if<std::unique_ptr<ks::Stage<2>>>(&entry)) timed.push_back({(*stage)->name()});

  long steps = 0, iterations = 0;
  int most_iterations = 0;
  const auto run_start = std::chrono::steady_clock::now();
  while (model.clock.time < scene.end_time * (1.0 - 1e-12) && model.measures.blow_up_reason.empty() &&
         model.failure.empty()) {
    std::size_t k = 0;
    for (const auto& entry : list.entries()) {
      const auto* owned = std::get_if<std::unique_ptr<ks::Stage<2>>>(&entry);
      if (!owned) continue;
      ks::Stage<2>* stage = owned->get();
      const auto start = std::chrono::steady_clock::now();
      if (stage->by_team()) {
        auto* team = static_cast<ks::TeamStage<2>*>(stage);
        team->prepare(model);
        ks::TeamBarrier barrier;
#pragma omp parallel
        team->team(model, barrier);
        team->finish(model);
      } else {
        static_cast<ks::SerialStage<2>*>(stage)->run(model);
      }
      timed[k++].seconds += seconds_since(start);
      if (stage->name() == "pressure_solve") {
        iterations += model.pressure_fields->status.iterations;
        most_iterations = std::max(most_iterations, model.pressure_fields->status.iterations);
      }
    }
    ++steps;
  }
  const double total = seconds_since(run_start);
  fmt::print("kickscope_stage_bench  dam_break{}{}, {} thread(s)\n", overrides.empty() ? "" : " --set ",
             fmt::join(overrides, " --set "), threads);
  fmt::print("  {} steps to t = {:.4g} s in {:.2f} s wall, {}\n", steps, model.clock.time, total,
             model.failure.empty() && model.measures.blow_up_reason.empty() ? "completed"
                                                                            : "stopped: " + model.failure +
                                                                                  model.measures.blow_up_reason);
  if (model.pressure_fields)
    fmt::print("  pressure solve: {:.1f} iterations a step on average, {} at most\n",
               static_cast<double>(iterations) / std::max(steps, 1L), most_iterations);
  fmt::print("  {:<64} {:>9} {:>7} {:>10}\n", "stage", "s", "share", "us/step");
  for (const Timed& t : timed)
    fmt::print("  {:<64} {:>9.3f} {:>6.1f}% {:>10.1f}\n", t.name, t.seconds, 100.0 * t.seconds / total,
               1e6 * t.seconds / std::max(steps, 1L));
  return 0;
}
