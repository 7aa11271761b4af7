// Still water: a layer started in hydrostatic equilibrium must stay at rest, with particle pressures on the
// column-weight line of docs/physics.md (P_hyd, free of the EOS). 2D: cases/still_water.json; 3D: a small
// box.
#include <omp.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "engine/analysis/hydrostatic.h"
#include "engine/scene/scene.h"
#include "engine/simulation/simulation.h"
#include "simulation_support.h"
#include "support.h"

namespace {

using ks_test::case_path;
using ks_test::column_weights;
using ks_test::PressureMismatch;
using ks_test::SingleThread;
using ks_test::worst_pressure_mismatch;

// The speed bound for fluid that should be at rest. The hydrostatic start takes J from the continuum
// profile; the grid's discrete equilibrium differs from it by at most about one cell of head, rho0 g h, at
// the free surface (the top row cannot see the pressure fall to zero inside its cell). Releasing a pressure
// mismatch dP launches an acoustic wave whose particle speed is dP / (rho0 c) (the acoustic impedance), so
// the adjustment moves the fluid no faster than g h / c: 1e-3 m/s for cases/still_water.json, 3e-4 of the
// free-fall speed sqrt(2 g H) = 2.8 m/s. A kick or a growing null-space mode goes far above it.
double equilibrium_adjustment_speed(const ks::Scene& scene, const ks::MaterialSpec& water) {
  const double g = std::abs(scene.gravity.back());
  const double c = std::sqrt(water.gamma * water.K / water.density);  // sound speed at J = 1
  return g * scene.cell_size / c;
}

// Runs to the end time and returns the largest particle speed seen after any step.
template <int Dim>
double run_to_end(ks::Simulation<Dim>& sim) {
  double max_speed = 0.0;
  while (!sim.reached_end_time()) {
    sim.step();
    if (!sim.measures().blow_up_reason.empty())
      FAIL("blew up at step " << sim.clock().step << ": " << sim.measures().blow_up_reason);
    max_speed = std::max(max_speed, sim.measures().max_speed);
  }
  return max_speed;
}

// The same over cell means (of the pressures and of the column weights of the particles in each cell):
// the measure for cell-averaged J, whose pressure is one value per cell. Its particles a quarter cell above
// and below the cell's centre see the centre's pressure, off their own column weight by rho0 g h / 4
// (11 % at two cells' depth); the cell's mean column weight is the centre's.
template <int Dim>
PressureMismatch worst_cell_mean_mismatch(const ks::Simulation<Dim>& sim, double surface_height,
                                          double min_depth) {
  const ks::Particles<Dim>& particles = sim.particles();
  const double h = sim.scene().cell_size;
  const std::vector<double> pressure = sim.particle_pressures();
  const std::vector<double> column_weight = column_weights(sim);
  struct Sums {
    double pressure = 0.0, column_weight = 0.0, height = 0.0;
    int count = 0;
  };
  std::map<std::vector<int>, Sums> cells;
  for (std::size_t p = 0; p < particles.size(); ++p) {
    std::vector<int> cell(Dim);
    for (int d = 0; d < Dim; ++d) cell[d] = static_cast<int>(std::floor(particles.position[p][d] / h));
    Sums& sums = cells[cell];
    sums.pressure += pressure[p], sums.column_weight += column_weight[p];
    sums.height += particles.position[p][Dim - 1], ++sums.count;
  }
  PressureMismatch worst;
  for (const auto& [cell, sums] : cells) {
    const double depth = surface_height - sums.height / sums.count;
    if (depth <= min_depth) continue;
    const double error = std::abs(sums.pressure - sums.column_weight) / sums.column_weight;
    if (error > worst.relative_error)
      worst = {error, depth, sums.pressure / sums.count, sums.column_weight / sums.count};
  }
  return worst;
}

}  // namespace

namespace {

// cases/still_water.json with `overrides`: at rest and on the column weight particle by particle.
void check_still_water_2d(const std::vector<std::string>& overrides) {
  SingleThread single_thread;
  const ks::Scene scene = ks::load_scene(case_path("still_water"), overrides);
  ks::Simulation<2> sim(scene);
  const double speed_bound = equilibrium_adjustment_speed(scene, sim.material());
  const double max_speed = run_to_end(sim);
  INFO("max speed over the run " << max_speed << " m/s, at the end " << sim.measures().max_speed
                                 << " m/s, bound g h / c = " << speed_bound << " m/s");
  CHECK(max_speed < speed_bound);

  // Measured against the local P_hyd, not against rho0 g H: at a depth d the first is stricter by H / d
  // (20 at two cells), and it is what "on the column-weight line" means at every depth. Column weight is
  // exact for fluid at rest; only the top two cells are left out, where the discrete free surface holds the
  // pressure some rho0 g h / 8 off it (the top row sits at half its head, 50 %): a boundary layer of the
  // grid, not a failure of equilibrium.
  const double surface_height = scene.bodies.front().max.back();
  const PressureMismatch worst = worst_pressure_mismatch(sim, surface_height, 2.0 * scene.cell_size);
  INFO("worst particle: depth " << worst.depth << " m, P = " << worst.pressure
                                << " Pa, column-weight P_hyd = " << worst.column_weight << " Pa");
  CHECK(worst.relative_error <= 0.02);
}

}  // namespace

TEST_CASE("still water in 2D stays at rest for 0.5 s with pressures on the column weight", "[verification]") {
  check_still_water_2d({});
}

// MLS-MPM's force (Hu et al. 2018): the discrete equilibrium of w_ip D^-1 (x_i - x_p) instead of grad w_ip.
TEST_CASE("still water stays at rest with MLS-MPM's force, with pressures on the column weight",
          "[verification][mls]") {
  check_still_water_2d({"solver.force=mls"});
}

// The investigation's fix (reports/kinematic-anomaly.md): cell-averaged J with the gap-filling packing
// correction and the cell-to-cell J diffusion at its largest delta. None of them may move water at rest or
// pull its pressures off the column weight, cell by cell: the diffusion takes the hydrostatic difference
// out of every face's flux, and a free surface or a wall has no face.
TEST_CASE("still water stays at rest with cell_J, the gap-filling correction and the J diffusion",
          "[verification]") {
  SingleThread single_thread;
  const ks::Scene scene = ks::load_scene(case_path("still_water"),
                                         {"solver.stabilization=cell_J", "solver.packing_correction=0.5",
                                          "solver.packing_fill_gaps=true", "solver.cell_J_diffusion=0.25"});
  ks::Simulation<2> sim(scene);
  const double speed_bound = equilibrium_adjustment_speed(scene, sim.material());
  const double max_speed = run_to_end(sim);
  INFO("max speed over the run " << max_speed << " m/s, bound g h / c = " << speed_bound << " m/s");
  CHECK(max_speed < speed_bound);
  const PressureMismatch worst =
      worst_cell_mean_mismatch(sim, scene.bodies.front().max.back(), 2.0 * scene.cell_size);
  INFO("worst cell: depth " << worst.depth << " m, P = " << worst.pressure
                            << " Pa, column-weight P_hyd = " << worst.column_weight << " Pa");
  CHECK(worst.relative_error <= 0.02);
}

TEST_CASE("still water in a small 3D box stays at rest", "[verification]") {
  SingleThread single_thread;
  // The 2D case's water in a 4 x 4 x 5-cell layer (640 particles). 0.2 s is some 50 acoustic periods
  // 4 H / c of the layer, long enough for a null-space mode or a kick to grow.
  const nlohmann::json document = nlohmann::json::parse(R"({
    "domain": {"size": [0.08, 0.08, 0.14], "cell_size": 0.02},
    "materials": {"water": {"density": 1000.0, "eos": "power", "K": 1.5e6, "gamma": 7.0, "viscosity": 0.5}},
    "bodies": [{"material": "water", "min": [0.0, 0.0, 0.0], "max": [0.08, 0.08, 0.1],
                "particles_per_cell": 2, "initial_state": "hydrostatic"}],
    "solver": {"kernel": "bspline2", "transfer": "apic", "cfl": 0.2},
    "end_time": 0.2,
    "output": {"frame_interval": 0.0}
  })");
  const ks::Scene scene = ks::parse_scene(document, {}, "still_water_3d");
  ks::Simulation<3> sim(scene);
  const double speed_bound = equilibrium_adjustment_speed(scene, sim.material());
  const double max_speed = run_to_end(sim);
  INFO("max speed over the run " << max_speed << " m/s, bound g h / c = " << speed_bound << " m/s");
  CHECK(max_speed < speed_bound);
}
