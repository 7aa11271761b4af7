// The implicit pressure integrator (solver.integrator "implicit_pressure", docs/physics.md): still water at
// rest on the column weight at every K, the projection's divergence within the solver's tolerance, the
// quarter-wave period at a finite K, a symmetric positive definite system, determinism and the scene's
// refusals.
#include <omp.h>

#include <Eigen/SparseCholesky>
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "engine/analysis/hydrostatic.h"
#include "engine/analysis/oscillation_period.h"
#include "engine/core/errors.h"
#include "engine/scene/scene.h"
#include "engine/simulation/simulation.h"
#include "engine/stages/cell_fields.h"
#include "engine/stages/pressure_solve.h"
#include "simulation_support.h"
#include "support.h"

namespace {

using ks_test::case_path;
using ks_test::hash_trajectory;
using ks_test::SingleThread;
using ks_test::worst_pressure_mismatch;

const std::string implicit = "solver.integrator=implicit_pressure";

template <int Dim>
double run_and_track_speed(ks::Simulation<Dim>& sim) {
  double max_speed = 0.0;
  while (!sim.reached_end_time()) {
    sim.step();
    REQUIRE(sim.failure().empty());
    REQUIRE(sim.measures().blow_up_reason.empty());
    max_speed = std::max(max_speed, sim.measures().max_speed);
  }
  return max_speed;
}

// dt max |div| of the face velocities u* + correction over the fluid cells, and the L2 norm of div u*.
template <int Dim>
std::pair<double, double> divergence_after_and_before(const ks::PressureFields<Dim>& f) {
  double largest_after = 0.0, before_squared = 0.0;
  const double h = f.grid.h();
  f.grid.for_each_interior_cell([&](const ks::IVec<Dim>& c) {
    if (f.unknown[f.grid.cell(c)] < 0) return;
    double after = 0.0, before = 0.0;
    for (int a = 0; a < Dim; ++a)
      for (int side = 0; side < 2; ++side) {
        ks::IVec<Dim> face = c;
        face[a] += side;
        const int k = f.grid.face(a, face);
        const double sign = side ? 1.0 : -1.0;
        after += sign * (f.face_velocity[a][k] + f.face_correction[a][k]) / h;
        before += sign * f.face_velocity[a][k] / h;
      }
    largest_after = std::max(largest_after, std::abs(after));
    before_squared += before * before;
  });
  return {largest_after, std::sqrt(before_squared)};
}

// A model of the scene with the pressure stages run on a random grid velocity at every node with mass.
ks::Model<2> projected_random_field(const ks::Scene& scene) {
  ks::Model<2> model(scene);
  model.dt = 1e-3;
  std::mt19937 random(7);
  std::uniform_real_distribution<double> speed(-1.0, 1.0);
  ks::cell_fields(model);
  // The nodes of the cells with particles, from their cell fields: the face velocities read the nodes' mass.
  const ks::MacGrid<2>& cells = model.pressure_fields->grid;
  cells.for_each_interior_cell([&](const ks::IVec<2>& c) {
    if (model.pressure_fields->volume[cells.cell(c)] <= 0.0) return;
    for (int corner = 0; corner < 4; ++corner) {
      const ks::IVec<2> node = c + ks::IVec<2>(corner & 1, corner >> 1);
      model.grid.mass[model.grid.index(node)] = 1.0;
    }
  });
  for (ks::Vec<2>& v : model.grid.velocity_new) v = ks::Vec<2>(speed(random), speed(random));
  ks::pressure_solve(model);
  return model;
}

}  // namespace

TEST_CASE("still water stays at rest on the column weight under the implicit integrator at every K",
          "[implicit][verification]") {
  SingleThread one;
  const std::string K = GENERATE(as<std::string>{}, "15000", "1.5e6", "2.2e9", "\"incompressible\"");
  const ks::Scene scene = ks::load_scene(case_path("still_water"), {implicit, "materials.water.K=" + K});
  ks::Simulation<2> sim(scene);
  const double max_speed = run_and_track_speed(sim);
  const double error =
      worst_pressure_mismatch(sim, scene.bodies.front().max.back(), 2.0 * scene.cell_size).relative_error;
  INFO("K = " << K << ": max speed " << max_speed << " m/s, worst column-weight error " << error);
  // The layer starts on the continuum's hydrostatic J, which the solve's discrete equilibrium meets when
  // the cells' start-of-step pressure is the particles' field at the centres (a linear fit, exact at the
  // surface) and gravity is not folded with the floor's images (stages/cell_fields.h, grid_update.h):
  // nothing is released. What moves the water is what the cycle cell -> particle -> cell smooths of the
  // pressure's curvature (B-splines: h^2 / 4 of it a step), which the compressibility term turns into a
  // volume change; it scales as 1 / K^2 and stays within a fiftieth of the acoustic g h / c that a
  // mismatch of a cell's head would release. Beyond it, each step's gravity g dt is removed to the
  // solver's tolerance: 1e-6 m/s is 1e-4 of g dt_max. A null-space mode, a kick or a node the correction
  // misses (the surface band of stages/pressure_correction.h) goes far above.
  const double g = std::abs(scene.gravity.back()), water_K = scene.materials.front().K;
  const double acoustic = std::isinf(water_K) ? 0.0 : g * scene.cell_size / std::sqrt(7.0 * water_K / 1000.0);
  CHECK(max_speed < std::max(0.02 * acoustic, 1e-6));
  CHECK(error <= 0.01);
}

TEST_CASE("still water in a small 3D box stays at rest under the implicit integrator",
          "[implicit][verification]") {
  SingleThread one;
  const nlohmann::json document = nlohmann::json::parse(R"({
    "domain": {"size": [0.08, 0.08, 0.14], "cell_size": 0.02},
    "materials": {"water": {"density": 1000.0, "eos": "tait", "K": 2.2e9, "viscosity": 0.5}},
    "bodies": [{"material": "water", "min": [0.0, 0.0, 0.0], "max": [0.08, 0.08, 0.1],
                "particles_per_cell": 2, "initial_state": "hydrostatic"}],
    "solver": {"integrator": "implicit_pressure", "cfl": 0.2},
    "end_time": 0.2,
    "output": {"frame_interval": 0.0}
  })");
  ks::Simulation<3> sim(ks::parse_scene(document, {}, "still_water_3d"));
  const double max_speed = run_and_track_speed(sim);
  INFO("max speed " << max_speed << " m/s");
  CHECK(max_speed < 1e-6);  // as in 2D: Tait's g h / c is below it
  CHECK(worst_pressure_mismatch(sim, 0.1, 2.0 * sim.scene().cell_size).relative_error <= 0.01);
}

TEST_CASE("the corrected face velocities are divergence free to the solver's tolerance", "[implicit]") {
  SingleThread one;
  // A closed box full of incompressible water (a region without a free surface: its pressure is fixed
  // only up to a constant) and the still-water layer under air.
  const std::vector<std::string> full_box = {implicit, "materials.water.K=\"incompressible\"",
                                             "bodies[0].max=[0.2, 0.2]", "domain.size=[0.2, 0.2]"};
  for (const auto& overrides :
       {full_box, std::vector<std::string>{implicit, "materials.water.K=\"incompressible\""}}) {
    const ks::Scene scene = ks::load_scene(case_path("still_water"), overrides);
    const ks::Model<2> model = projected_random_field(scene);
    const ks::PressureFields<2>& f = *model.pressure_fields;
    REQUIRE(f.status.converged);
    REQUIRE(f.status.unknowns > 100);
    const auto [after, before] = divergence_after_and_before(f);
    INFO("max |div| after " << after << " 1/s, |div u*|_2 " << before << " 1/s, " << f.status.iterations
                            << " iterations, residual " << f.status.residual);
    // The system's rows are the cells' divergences: the residual's largest entry is at most its norm,
    // tolerance |b| = tolerance |div u*|_2.
    CHECK(after <= scene.solver.pressure_tolerance * before * (1.0 + 1e-6));
    CHECK(before > 100.0);  // the random field was far from divergence free
    CHECK(f.status.divergence == Approx(model.dt * after));
  }
}

TEST_CASE("the pressure system is symmetric positive definite on a partly filled grid", "[implicit]") {
  SingleThread one;
  for (const std::string K : {"2.2e9", "\"incompressible\""}) {
    ks::Simulation<2> sim(ks::load_scene(case_path("dam_break"), {implicit, "materials.water.K=" + K}));
    while (sim.clock().time < 0.3) sim.step();  // the surge runs along the floor: many surface cells
    const ks::PressureFields<2>& f = *sim.model().pressure_fields;
    const Eigen::SparseMatrix<double>& lower = f.matrix;
    INFO("K = " << K << ", " << f.status.unknowns << " unknowns");
    REQUIRE(f.status.unknowns > 500);
    // Only the lower triangle is stored; each off-diagonal is the face's -coefficient, the same for both
    // of its cells, and each row's diagonal at least the sum of its off-diagonals' magnitudes.
    std::vector<double> off_diagonal_sum(lower.rows(), 0.0);
    bool upper_entries = false;
    for (int column = 0; column < lower.outerSize(); ++column)
      for (Eigen::SparseMatrix<double>::InnerIterator it(lower, column); it; ++it) {
        if (it.row() < it.col()) upper_entries = true;
        if (it.row() == it.col()) continue;
        CHECK(it.value() < 0.0);
        off_diagonal_sum[it.row()] += -it.value();
        off_diagonal_sum[it.col()] += -it.value();
      }
    CHECK_FALSE(upper_entries);
    // (up to the rounding of the two sums, which add the same terms in different orders)
    int not_dominant = 0;
    for (int row = 0; row < lower.rows(); ++row)
      if (lower.coeff(row, row) < off_diagonal_sum[row] * (1.0 - 1e-12)) ++not_dominant;
    CHECK(not_dominant == 0);
    const Eigen::SparseMatrix<double> full = lower.selfadjointView<Eigen::Lower>();
    CHECK((full - Eigen::SparseMatrix<double>(full.transpose())).norm() == 0.0);
    const Eigen::SimplicialLLT<Eigen::SparseMatrix<double>> cholesky(full);
    CHECK(cholesky.info() == Eigen::Success);
  }
}

TEST_CASE("a released column at a finite K rings with the quarter-wave period under the implicit integrator",
          "[implicit][verification]") {
  SingleThread one;
  // 2e-4 s resolves the period 4 H / c = 0.030 s in some 150 steps; backward Euler damps each period by
  // about 12 %, so 0.15 s still holds five crossings.
  const ks::Scene scene =
      ks::load_scene(case_path("column_oscillation"), {implicit, "solver.dt_max=2e-4", "end_time=0.15"});
  ks::Simulation<2> sim(scene);
  ks::FloorPressure<2> floor(sim);
  while (!sim.reached_end_time()) {
    sim.step();
    REQUIRE(sim.failure().empty());
    floor.sample(sim);
  }
  const std::optional<double> period = ks::mean_crossing_period(floor.signal());
  REQUIRE(period.has_value());
  const double quarter_wave = ks::quarter_wave_period(scene);
  INFO("T = " << *period << " s, 4 H / c = " << quarter_wave << " s");
  CHECK(std::abs(*period / quarter_wave - 1.0) < 0.05);
}

TEST_CASE("the implicit integrator is bit-identical on 1 and 2 threads and after a restore",
          "[implicit][determinism]") {
  const ks::Scene scene =
      ks::load_scene(case_path("dam_break"), {implicit, "materials.water.eos=tait", "materials.water.K=2.2e9",
                                              "end_time=0.4", "output.frame_interval=0"});
  const std::vector<std::uint64_t> one = hash_trajectory(scene, 1);
  REQUIRE(one.size() > 300);
  CHECK(one == hash_trajectory(scene, 2));

  SingleThread single;
  ks::Simulation<2> straight(scene);
  while (straight.clock().time < 0.2) straight.step();
  ks::Simulation<2> restored(scene);
  restored.restore(ks::Particles<2>(straight.particles()), straight.clock(), straight.dissipated_energy(),
                   straight.resorts());
  REQUIRE(restored.state_hash() == straight.state_hash());
  for (int s = 0; s < 100; ++s) {
    straight.step();
    restored.step();
    REQUIRE(restored.state_hash() == straight.state_hash());
  }
}

TEST_CASE("the implicit integrator's fields are validated with their paths", "[implicit][scene][bad input]") {
  const auto refused = [](const std::vector<std::string>& overrides) -> std::string {
    try {
      ks::load_scene(case_path("dam_break"), overrides);
    } catch (const ks::SceneError& error) {
      return error.path();
    }
    return "(accepted)";
  };
  CHECK(refused({"solver.integrator=semi_implicit"}) == "solver.integrator");
  CHECK(refused({implicit, "solver.pressure_tolerance=-1e-6"}) == "solver.pressure_tolerance");
  CHECK(refused({implicit, "solver.pressure_tolerance=0"}) == "solver.pressure_tolerance");
  CHECK(refused({implicit, "solver.dt_max=0"}) == "solver.dt_max");
  CHECK(refused({implicit, "solver.dt_max=-1e-3"}) == "solver.dt_max");
  CHECK(refused({implicit, "solver.pressure_max_iterations=0"}) == "solver.pressure_max_iterations");
  CHECK(refused({"materials.water.K=\"incompressible\""}) == "materials.water.K");  // needs the implicit
  CHECK(refused({"materials.water.K=\"soft\""}) == "materials.water.K");
  CHECK(refused({implicit, "solver.stabilization=cell_J"}) == "solver.stabilization");
  CHECK(refused({implicit, "solver.dt_max=5e-4", "materials.water.K=\"incompressible\""}) == "(accepted)");
}

TEST_CASE("the implicit integrator's stage list reads as its algorithm", "[implicit][stages]") {
  const ks::Simulation<2> sim(ks::load_scene(case_path("dam_break"), {implicit}));
  CHECK(sim.stage_names() ==
        std::vector<std::string>{"time_step",
                                 "bin_and_sort",
                                 "volume_stress",
                                 "p2g (mass, momentum, stress force)",
                                 "[after_p2g]",
                                 "grid_update with gravity",
                                 "boundary_conditions",
                                 "cell_fields",
                                 "pressure_solve",
                                 "pressure_correction",
                                 "boundary_conditions",
                                 "[after_grid_update]",
                                 "particle_pressure",
                                 "g2p (velocity, position) and deformation update with v^{n+1}",
                                 "J_from_pressure",
                                 "[after_g2p]",
                                 "advance_clock",
                                 "clear_grid",
                                 "measures",
                                 "[end_of_step]"});
}

TEST_CASE("a state switches integrator both ways, its pressure taken from the EOS or dropped", "[implicit]") {
  SingleThread one;
  ks::Simulation<2> explicit_run(ks::load_scene(case_path("dam_break"), {"materials.water.K=1.5e6"}));
  while (explicit_run.clock().time < 0.05) explicit_run.step();
  const ks::Scene implicit_scene =
      ks::load_scene(case_path("dam_break"), {implicit, "materials.water.K=1.5e6"});
  ks::Simulation<2> implicit_run(implicit_scene);
  ks::Particles<2> state = explicit_run.particles();
  CHECK_FALSE(implicit_run.misfit(state).empty());  // no pressure array yet
  const std::vector<std::string> changes = implicit_run.conform(state);
  CHECK(std::find(changes.begin(), changes.end(), "pressure: added, P(J)") != changes.end());
  const std::vector<double> eos_pressure = explicit_run.particle_pressures();
  REQUIRE(state.pressure.size() == eos_pressure.size());
  for (std::size_t p = 0; p < state.pressure.size(); p += 97) CHECK(state.pressure[p] == eos_pressure[p]);
  implicit_run.restore(std::move(state), explicit_run.clock(), explicit_run.dissipated_energy(),
                       explicit_run.resorts());
  for (int s = 0; s < 50; ++s) {
    implicit_run.step();
    REQUIRE(implicit_run.failure().empty());
  }
  CHECK(implicit_run.measures().max_speed < 3.0);  // still the slump, no kick from the switch

  ks::Particles<2> back = implicit_run.particles();
  ks::Simulation<2> explicit_again(ks::load_scene(case_path("dam_break"), {"materials.water.K=1.5e6"}));
  const std::vector<std::string> dropped = explicit_again.conform(back);
  CHECK(std::find(dropped.begin(), dropped.end(), "pressure: dropped") != dropped.end());
  CHECK(back.pressure.empty());
  CHECK(explicit_again.misfit(back).empty());
}

TEST_CASE("the implicit integrator is bit-identical on 1 and 2 threads with every transfer and kernel",
          "[implicit][determinism]") {
  const std::string variant = GENERATE(as<std::string>{}, "solver.transfer=pic", "solver.transfer=flip",
                                       "solver.transfer=blend", "solver.transfer=xpic", "solver.kernel=gimp",
                                       "solver.kernel=bspline3", "solver.deformation=F");
  const ks::Scene scene =
      ks::load_scene(case_path("dam_break"), {implicit, variant, "end_time=0.1", "output.frame_interval=0"});
  const std::vector<std::uint64_t> one = hash_trajectory(scene, 1);
  INFO(variant << ": " << one.size() - 1 << " steps");
  REQUIRE(one.size() > 90);
  CHECK(one == hash_trajectory(scene, 2));
}
