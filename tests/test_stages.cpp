// The step as a list of stages (engine/schemes/, engine/stages/) run by the executor
// (engine/executor/executor.h): each scheme's list as it reads, the stages one by one, and the executor's
// one freedom, which stages share a parallel region, never changing what they compute.
#include <omp.h>

#include <algorithm>
#include <atomic>
#include <catch2/catch.hpp>
#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "engine/executor/executor.h"
#include "engine/schemes/scheme.h"
#include "engine/simulation/simulation.h"
#include "engine/stages/bin_and_sort.h"
#include "engine/stages/grid_update.h"
#include "engine/stages/volume_stress.h"
#include "support.h"

namespace {

using ks_test::case_path;

std::vector<std::string> stage_names(const std::vector<std::string>& overrides) {
  return ks::Simulation<2>(ks::load_scene(case_path("dam_break"), overrides)).stage_names();
}

bool lists(const std::vector<std::string>& names, const std::string& name) {
  return std::find(names.begin(), names.end(), name) != names.end();
}

// An observer of one point that does nothing.
struct Watching final : ks::StageObserver<2> {
  ks::StepPoint point;
  explicit Watching(ks::StepPoint p) : point(p) {}
  bool watches(ks::StepPoint p) const override { return p == point; }
  void at_point(ks::StepPoint, const ks::Simulation<2>&) override {}
};

}  // namespace

TEST_CASE("each scheme's stage list reads as the algorithm, with the observers' points in their places",
          "[stages]") {
  const std::vector<std::string> start = {"time_step", "bin_and_sort"};
  const std::vector<std::string> end = {"[after_g2p]", "advance_clock", "clear_grid", "measures",
                                        "[end_of_step]"};
  auto with = [&](std::vector<std::string> middle) {
    std::vector<std::string> all = start;
    all.insert(all.end(), middle.begin(), middle.end());
    all.insert(all.end(), end.begin(), end.end());
    return all;
  };
  CHECK(stage_names({}) == with({"volume_stress", "p2g (mass, momentum, force)", "[after_p2g]", "grid_update",
                                 "boundary_conditions", "[after_grid_update]",
                                 "g2p (velocity, position) and deformation update with v^{n+1}"}));
  CHECK(stage_names({"solver.scheme=usf"}) ==
        with({"p2g (mass, momentum)", "grid_velocity (v^n)", "deformation_update with v^n", "volume_stress",
              "p2g (force)", "[after_p2g]", "grid_update", "boundary_conditions", "[after_grid_update]",
              "g2p (velocity, position)"}));
  CHECK(stage_names({"solver.scheme=musl"}) ==
        with({"volume_stress", "p2g (mass, momentum, force)", "[after_p2g]", "grid_update",
              "boundary_conditions", "[after_grid_update]", "g2p (velocity)", "clear_nodal_momentum",
              "p2g (momentum)", "grid_velocity (remapped)",
              "g2p (position) and deformation update with the remapped v"}));
  // MLS-MPM's force and velocity gradient named where they act.
  CHECK(stage_names({"solver.force=mls"}) ==
        with({"volume_stress", "p2g (mass, momentum, MLS-MPM force)", "[after_p2g]", "grid_update",
              "boundary_conditions", "[after_grid_update]",
              "g2p (velocity, position) and deformation update with v^{n+1} (MLS-MPM's gradient)"}));
  CHECK(stage_names({"solver.force=mls", "solver.scheme=usf"}) ==
        with({"p2g (mass, momentum)", "grid_velocity (v^n)", "deformation_update with v^n (MLS-MPM's gradient)",
              "volume_stress", "p2g (MLS-MPM force)", "[after_p2g]", "grid_update", "boundary_conditions",
              "[after_grid_update]", "g2p (velocity, position)"}));
}

TEST_CASE("a remedy's stage is in the list only when the solver asks for it, in its place", "[stages]") {
  const std::vector<std::string> plain = stage_names({});
  for (const char* stage : {"packing_overfill", "particle_shifting", "cell_averaged_J", "flip_blend", "xpic",
                            "nodal_pressure_smoothing"})
    CHECK_FALSE(lists(plain, stage));
  const std::vector<std::string> fix =
      stage_names({"solver.stabilization=cell_J", "solver.packing_correction=0.5"});
  const auto at = [&](const std::string& name) {
    return std::find(fix.begin(), fix.end(), name) - fix.begin();
  };
  CHECK(at("packing_overfill") == at("bin_and_sort") + 1);
  CHECK(at("particle_shifting") > at("g2p (velocity, position) and deformation update with v^{n+1}"));
  CHECK(at("cell_averaged_J") == at("particle_shifting") + 1);
  CHECK(at("[after_g2p]") == at("cell_averaged_J") + 1);
  CHECK(lists(stage_names({"solver.transfer=blend"}), "flip_blend"));
  CHECK(lists(stage_names({"solver.transfer=xpic"}), "xpic"));
  const std::vector<std::string> smoothing = stage_names({"solver.stabilization=pressure_smoothing"});
  CHECK(std::vector<std::string>(smoothing.begin() + 2, smoothing.begin() + 6) ==
        std::vector<std::string>{"p2g (mass, momentum)", "nodal_pressure_smoothing", "volume_stress",
                                 "p2g (force)"});
}

TEST_CASE("the executor shares a region among consecutive team stages and ends it at a watched point",
          "[stages]") {
  ks::Simulation<2> sim(ks::load_scene(case_path("dam_break"), {}));
  const std::string scatter =
      "region: volume_stress, p2g (mass, momentum, force), grid_update, boundary_conditions";
  CHECK(sim.execution_plan() ==
        std::vector<std::string>{"serial: time_step", "serial: bin_and_sort", scatter,
                                 "serial: g2p (velocity, position) and deformation update with v^{n+1}",
                                 "serial: advance_clock", "region: clear_grid, measures"});
  Watching after_p2g(ks::StepPoint::after_p2g);
  sim.set_observer(&after_p2g, {});
  const std::vector<std::string> split = sim.execution_plan();
  CHECK(std::vector<std::string>(split.begin() + 2, split.begin() + 5) ==
        std::vector<std::string>{"region: volume_stress, p2g (mass, momentum, force)",
                                 "observers: [after_p2g]", "region: grid_update, boundary_conditions"});
}

TEST_CASE("the observers see the grid between the stages around their point: after_p2g before its velocities",
          "[stages]") {
  ks_test::SingleThread one;
  ks::Simulation<2> sim(ks::load_scene(case_path("dam_break"), {}));
  struct Check final : ks::StageObserver<2> {
    int after_p2g_stale = 0, after_update_wrong = 0, after_update_nodes = 0;
    void at_point(ks::StepPoint point, const ks::Simulation<2>& s) override {
      const ks::Grid<2>& grid = s.grid();
      for (std::size_t i = 0; i < grid.node_count(); ++i) {
        if (grid.mass[i] <= 0.0 || !grid.is_physical(grid.node_of(static_cast<int>(i)))) continue;
        const bool formed = grid.velocity[i] == ks::velocity_from_momentum(grid.momentum[i], grid.mass[i]);
        if (point == ks::StepPoint::after_p2g && !formed) ++after_p2g_stale;
        if (point == ks::StepPoint::after_grid_update) ++after_update_nodes, after_update_wrong += !formed;
      }
    }
  } check;
  sim.set_observer(&check, {});
  for (int s = 0; s < 20; ++s) sim.step();
  CHECK(check.after_p2g_stale > 0);  // the velocities still the last step's: the grid update comes after
  CHECK(check.after_update_nodes > 0);
  CHECK(check.after_update_wrong == 0);
}

TEST_CASE("team stages that share a region meet at a barrier where what they touch overlaps", "[stages]") {
  omp_set_num_threads(2);
  ks::Model<2> model(ks::load_scene(case_path("still_water"), {}));
  std::vector<std::atomic<int>> written(2);
  std::atomic<int> seen_before_written{0};
  ks::StageList<2> list;
  // The first stage writes a slot per thread, thread 0 late; the second reads every slot.
  list.team("write", ks::Touches::grid, [&](ks::Model<2>&, ks::TeamBarrier&) {
    if (omp_get_thread_num() == 0) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    written[omp_get_thread_num()].store(1);
  });
  list.team("read", ks::Touches::both, [&](ks::Model<2>&, ks::TeamBarrier&) {
    for (auto& slot : written)
      if (slot.load() == 0) ++seen_before_written;
  });
  ks::Executor<2> executor;
  executor.plan(list, [](ks::StepPoint) { return false; });
  REQUIRE(executor.describe() == std::vector<std::string>{"region: write, read"});
  int team = 0;
#pragma omp parallel
#pragma omp single
  team = omp_get_num_threads();
  REQUIRE(team == 2);
  executor.step(model, 1, [](ks::StepPoint) {});
  CHECK(seen_before_written == 0);
  omp_set_num_threads(1);
}

TEST_CASE("the grid update forms v = p / m and v + dt f / m, and holds a node below the small mass",
          "[stages]") {
  ks_test::SingleThread one;
  ks::Model<2> model(ks::load_scene(case_path("still_water"), {"solver.small_mass_fraction=0.1"}));
  ks::bin_and_sort(model);
  model.dt = 1e-3;
  ks::Grid<2>& grid = model.grid;
  const int heavy = grid.index({10, 10}), light = grid.index({11, 10}), empty = grid.index({12, 10});
  const double full = model.full_cell_mass();
  grid.mass[heavy] = 0.5 * full, grid.mass[light] = 0.05 * full, grid.mass[empty] = 0.0;
  for (const int i : {heavy, light, empty}) grid.momentum[i] = {2.0, -1.0}, grid.force[i] = {4.0, 8.0};
  grid.momentum[empty].setZero();
  ks::TeamBarrier barrier;
#pragma omp parallel
  ks::grid_update(model, barrier);
  const ks::Vec<2> v_heavy = grid.momentum[heavy] / grid.mass[heavy];
  CHECK(grid.velocity[heavy] == v_heavy);
  CHECK((grid.velocity_new[heavy] - (v_heavy + model.dt / grid.mass[heavy] * grid.force[heavy])).norm() ==
        0.0);
  CHECK(grid.velocity_new[light] ==
        grid.velocity[light]);  // held: a = f / m would be ten times the heavy one's
  CHECK(grid.velocity[empty] == ks::Vec<2>::Zero());
  CHECK(grid.velocity_new[empty] == ks::Vec<2>::Zero());
}

TEST_CASE("the stress stage forms J V0 sigma unless the measures have formed it for this state", "[stages]") {
  ks_test::SingleThread one;
  ks::Model<2> model(ks::load_scene(case_path("still_water"), {}));
  const std::size_t p = model.particles.size() / 2;
  model.particles.J[p] = 0.99;
  model.particles.velocity_gradient[p] << 1.0, 2.0, 3.0, 4.0;
  model.volume_stress[p].setConstant(7.0);
  model.volume_stress_current = true;
  ks::TeamBarrier barrier;
#pragma omp parallel
  ks::volume_stress(model, barrier);
  CHECK(model.volume_stress[p] == ks::Mat<2>::Constant(7.0));
  model.volume_stress_current = false;
#pragma omp parallel
  ks::volume_stress(model, barrier);
  const double J = 0.99, V0 = model.particles.reference_volume[p], mu = model.material.viscosity;
  const double P = std::get<ks::PowerLawEos>(model.eos).pressure(J);
  const ks::Mat<2> L = model.particles.velocity_gradient[p], D = 0.5 * (L + L.transpose());
  const ks::Mat<2> sigma =
      -P * ks::Mat<2>::Identity() + 2.0 * mu * (D - D.trace() / 3.0 * ks::Mat<2>::Identity());
  CHECK((model.volume_stress[p] - J * V0 * sigma).norm() <= 1e-12 * (J * V0 * sigma).norm());
}

TEST_CASE("bin and sort re-sorts the particle arrays by tile every sort_interval steps, no more",
          "[stages]") {
  ks_test::SingleThread one;
  ks::Model<2> model(ks::load_scene(case_path("dam_break"), {"solver.sort_interval=3"}));
  std::reverse(model.particles.id.begin(), model.particles.id.end());  // an order the sort must undo
  std::reverse(model.particles.position.begin(), model.particles.position.end());
  for (std::int64_t step = 0; step < 7; ++step) {
    model.clock.step = step;
    ks::bin_and_sort(model);
  }
  CHECK(model.resorts == 3);  // steps 0, 3 and 6
  // The arrays are in tile order (4 x 4 cells, x fastest), each tile's particles as they came.
  const double h = model.grid.h;
  const int tiles_x = (model.grid.cells[0] + 3) / 4;
  std::vector<int> tile;
  for (const ks::Vec<2>& x : model.particles.position)
    tile.push_back(static_cast<int>(x[0] / h) / 4 + tiles_x * (static_cast<int>(x[1] / h) / 4));
  CHECK(std::is_sorted(tile.begin(), tile.end()));
  // The sort is stable: within a tile the particles keep the (reversed) order they came in.
  std::size_t first_tile_end = 0;
  while (first_tile_end < tile.size() && tile[first_tile_end] == tile.front()) ++first_tile_end;
  REQUIRE(first_tile_end > 1);
  CHECK(std::is_sorted(model.particles.id.begin(), model.particles.id.begin() + first_tile_end,
                       std::greater<>()));
}
