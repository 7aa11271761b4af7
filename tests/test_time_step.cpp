// The time step's end: no sliver of a last step (its tiny dt would turn the transfer's own velocity
// change into a huge acceleration, a false kick at the end time), and the cut steps are marked so that
// no checkpoint is taken off the path of a longer run.
#include <catch2/catch.hpp>
#include <vector>

#include "engine/scene/scene.h"
#include "engine/simulation/simulation.h"
#include "support.h"

TEST_CASE("the last two steps share what is left of less than two steps before the end time", "[stepper]") {
  ks_test::SingleThread single_thread;
  // 0.001 s with a fixed 3e-4 s: 3e-4, 3e-4, then 4e-4 left, shared as 2e-4 and 2e-4 (not 3e-4 and 1e-4).
  const ks::Scene scene = ks::load_scene(ks_test::case_path("still_water"),
                                         {"solver.dt=3e-4", "end_time=0.001", "output.frame_interval=0"});
  ks::Simulation<2> sim(scene);
  std::vector<double> steps;
  std::vector<bool> cut;
  while (!sim.reached_end_time()) {
    sim.step();
    steps.push_back(sim.clock().last_dt);
    cut.push_back(sim.last_step_cut_for_end_time());
  }
  REQUIRE(steps.size() == 4);
  CHECK(steps[0] == 3e-4);
  CHECK(steps[1] == 3e-4);
  CHECK(steps[2] == Approx(2e-4).epsilon(1e-12));
  CHECK(steps[3] == Approx(2e-4).epsilon(1e-12));
  CHECK(cut == std::vector<bool>{false, false, true, true});
  CHECK(sim.clock().time == Approx(0.001).epsilon(1e-14));
}

TEST_CASE("an artificial bulk viscosity caps the CFL number at its diffusion limit 1 / (2 d alpha)",
          "[stepper]") {
  ks_test::SingleThread single_thread;
  // alpha = 2: its diffusivity alpha c h allows dt <= h / (2 d alpha c), CFL 0.125, below the scene's 0.2.
  const ks::Scene scene =
      ks::load_scene(ks_test::case_path("still_water"),
                     {"solver.bulk_viscosity=2", "end_time=0.01", "output.frame_interval=0"});
  ks::Simulation<2> sim(scene);
  while (!sim.reached_end_time()) {
    sim.step();
    if (!sim.last_step_cut_for_end_time()) CHECK(sim.effective_cfl() <= 0.125 * (1.0 + 1e-12));
  }
  CHECK(sim.effective_cfl() > 0.0);
  CHECK(sim.measures().max_speed < 1e-3);  // still water stays still with the damping on
}
