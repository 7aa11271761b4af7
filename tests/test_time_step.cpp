// The time step's end: no sliver of a last step (its tiny dt would turn the transfer's own velocity
// change into a huge acceleration, a false kick at the end time), and the cut steps are marked so that
// no checkpoint is taken off the path of a longer run. The limits beside the CFL number: the artificial
// bulk viscosity's, and the gravity waves' of the implicit integrator.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <fmt/format.h>
#include <string>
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

namespace {

// A layer of real water, `depth` deep along -g (g along -x or -y, or none), in a box 2 m long that way and
// 0.4 m across, under the implicit integrator (h = 1 cm, CFL 0.2, dt_max 1e-3 s).
ks::Scene deep_layer(double gx, double gy, double depth) {
  const bool sideways = gx != 0.0;
  const std::string text = fmt::format(
      R"({{"domain": {{"size": {}, "cell_size": 0.01}},
    "gravity": [{}, {}],
    "materials": {{"water": {{"density": 1000.0, "eos": "tait", "K": 2.2e9, "viscosity": 0.5}}}},
    "bodies": [{{"material": "water", "min": [0.0, 0.0], "max": {}, "particles_per_cell": 2}}],
    "solver": {{"integrator": "implicit_pressure", "cfl": 0.2, "dt_max": 1e-3}},
    "end_time": 0.01,
    "output": {{"frame_interval": 0.0}}}})",
      sideways ? "[2.0, 0.4]" : "[0.4, 2.0]", gx, gy,
      sideways ? fmt::format("[{}, 0.4]", depth) : fmt::format("[0.4, {}]", depth));
  return ks::parse_scene(nlohmann::json::parse(text), {}, "deep_layer");
}

}  // namespace

TEST_CASE("the implicit integrator's step holds the gravity waves' CFL number on deep water",
          "[stepper][implicit]") {
  ks_test::SingleThread single_thread;
  SECTION("1.6 m deep: sqrt(g D) = 4 m/s allows 5e-4 s, under dt_max, whichever way gravity points") {
    for (const int axis : {1, 0}) {
      INFO("gravity along -" << (axis == 0 ? "x" : "y"));
      ks::Simulation<2> sim(deep_layer(axis == 0 ? -9.81 : 0.0, axis == 1 ? -9.81 : 0.0, 1.6));
      // D: the highest particle above the floor along -g (the domain's lowest point is the origin here).
      double depth = 0.0;
      for (const ks::Vec<2>& x : sim.particles().position) depth = std::max(depth, x[axis]);
      const double expected = 0.2 * 0.01 / std::sqrt(9.81 * depth);
      REQUIRE(expected < 0.6e-3);
      CHECK(sim.measures().max_height == Approx(depth).epsilon(1e-14));
      CHECK(sim.time_step_for_next() == Approx(expected).epsilon(1e-14));
      sim.step();
      CHECK(sim.clock().last_dt == Approx(expected).epsilon(1e-14));
      CHECK(sim.model().gravity_wave_cfl == Approx(0.2).epsilon(1e-14));
    }
  }
  SECTION("a shallow layer keeps dt_max, and without gravity there is no such limit") {
    ks::Simulation<2> shallow(deep_layer(0.0, -9.81, 0.3));
    CHECK(shallow.time_step_for_next() == 1e-3);  // 0.2 h / sqrt(g 0.3 m) = 1.17e-3 s
    ks::Simulation<2> weightless(deep_layer(0.0, 0.0, 1.6));
    CHECK(weightless.measures().max_height == 0.0);
    CHECK(weightless.time_step_for_next() == 1e-3);
  }
}
