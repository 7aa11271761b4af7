// Column oscillation: a water column as wide as the domain, released stress-free under gravity, rings about
// hydrostatic equilibrium with the quarter-wave period T = 4 H / c, c = sqrt(gamma K / rho0)
// (cases/column_oscillation.json). The period is read from the floor pressure, through the functions the
// run's oscillation_period metric uses (analysis/oscillation_period.h).
#include <omp.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "engine/analysis/oscillation_period.h"
#include "engine/scene/scene.h"
#include "engine/simulation/simulation.h"
#include "support.h"

namespace {

using ks_test::case_path;
using ks_test::SingleThread;

// The period, or a test failure when the signal holds less than two whole periods.
double period_of(const ks::TimeSignal& signal) {
  const std::optional<double> period = ks::mean_crossing_period(signal);
  REQUIRE(period.has_value());
  return *period;
}

// The floor pressure of an MPM run (analysis/oscillation_period.h), after every step.
ks::TimeSignal mpm_floor_pressure(const ks::Scene& scene) {
  ks::Simulation<2> sim(scene);
  ks::FloorPressure<2> floor(sim);
  while (!sim.reached_end_time()) {
    sim.step();
    if (!sim.measures().blow_up_reason.empty())
      FAIL("blew up at step " << sim.clock().step << ": " << sim.measures().blow_up_reason);
    floor.sample(sim);
  }
  return floor.signal();
}

struct Column {
  double height, rho0, K, gamma, gravity;  // m, kg/m^3, Pa, -, m/s^2
};

Column column_of(const ks::Scene& scene) {
  const ks::MaterialSpec& water = scene.materials.at(scene.bodies.front().material_index);
  const ks::BodySpec& body = scene.bodies.front();
  return {body.max[1] - body.min[1], water.density, water.K, water.gamma, std::abs(scene.gravity[1])};
}

// The continuum answer for the same released column, from a converged 1D Lagrangian finite-difference solve
// of rho0 u_tt = -dP(J)/dY - rho0 g (J = 1 + u_Y, floor fixed, top free), its floor pressure read like the
// MPM one. 4 H / c is the small-load limit: the gravity-prestressed column is stiffer where it strains most
// (K_t / J = gamma K J^-(gamma+1) grows with depth), which shortens the period by about
// (gamma + 1)/gamma (1/4 + 1/pi^2) rho0 g H / K, -0.8 % here, more than the MPM discretisation error at
// h = 1 cm. So the error that must fall with h is measured against this reference; against 4 H / c it falls
// too (1.0 % to 0.8 %), but only because the coarse run's own error shares the sign of that offset.
// 400 cells: the reference period moves by under 1e-4 relative between 100 and 1600 cells.
double continuum_period(const Column& column, double end_time) {
  constexpr int cells = 400;
  const double dY = column.height / cells;
  const double dt = 0.3 * dY / std::sqrt(column.gamma * column.K / column.rho0);
  auto pressure = [&](double J) { return column.K * (std::pow(J, -column.gamma) - 1.0); };
  std::vector<double> J(cells, 1.0), velocity(cells + 1, 0.0), P(cells);  // J per cell, velocity per node
  ks::TimeSignal floor;
  for (double t = 0.0; t < end_time; t += dt) {
    for (int i = 0; i < cells; ++i) P[i] = pressure(J[i]);
    for (int i = 1; i <= cells; ++i) {  // node 0 is the floor; node `cells` the free top, half a cell of mass
      const double above = i < cells ? P[i] : 0.0;
      const double mass = column.rho0 * dY * (i < cells ? 1.0 : 0.5);
      velocity[i] += dt * ((P[i - 1] - above) / mass - column.gravity);
    }
    for (int i = 0; i < cells; ++i) J[i] += dt * (velocity[i + 1] - velocity[i]) / dY;
    floor.time.push_back(t + dt);
    floor.value.push_back(pressure(J[0]));
  }
  return period_of(floor);
}

struct PeriodMeasurement {
  double period, quarter_wave, continuum;  // s
  double error_vs_quarter_wave() const { return std::abs(period / quarter_wave - 1.0); }
  double error_vs_continuum() const { return std::abs(period / continuum - 1.0); }
};

PeriodMeasurement measure_period(const std::vector<std::string>& overrides) {
  const ks::Scene scene = ks::load_scene(case_path("column_oscillation"), overrides);
  const Column column = column_of(scene);
  return {period_of(mpm_floor_pressure(scene)), ks::quarter_wave_period(scene),
          continuum_period(column, scene.end_time)};
}

// The column under `overrides` at h = 1 cm and at 5 mm (still 2 particles per cell): the period within 3 %
// of 4 H / c at both, and the error against the continuum falling as h halves.
void check_period_converges(const std::vector<std::string>& overrides) {
  SingleThread single_thread;
  std::vector<std::string> fine_overrides = overrides;
  fine_overrides.push_back("domain.cell_size=0.005");
  const PeriodMeasurement coarse = measure_period(overrides);
  const PeriodMeasurement fine = measure_period(fine_overrides);
  INFO("4 H / c = " << coarse.quarter_wave << " s, continuum 1D period " << coarse.continuum << " s");
  INFO("h = 1 cm:  T = " << coarse.period << " s, error vs 4 H / c " << coarse.error_vs_quarter_wave()
                         << ", vs continuum " << coarse.error_vs_continuum());
  INFO("h = 5 mm:  T = " << fine.period << " s, error vs 4 H / c " << fine.error_vs_quarter_wave()
                         << ", vs continuum " << fine.error_vs_continuum());
  CHECK(coarse.error_vs_quarter_wave() < 0.03);
  CHECK(fine.error_vs_quarter_wave() < 0.03);
  CHECK(fine.error_vs_continuum() < coarse.error_vs_continuum());
}

}  // namespace

TEST_CASE("a released column rings with the quarter-wave period 4 H / c, converging as h halves",
          "[verification]") {
  check_period_converges({});
}

// MLS-MPM's force and velocity gradient (Hu et al. 2018) ring with the same quarter-wave period.
TEST_CASE(
    "a released column rings with the quarter-wave period under MLS-MPM's force, converging as h halves",
    "[verification][mls]") {
  check_period_converges({"solver.force=mls"});
}

namespace {

// Half the range of the signal over [from, to): the amplitude of a ringing whose higher harmonics have died.
double amplitude_between(const ks::TimeSignal& signal, double from, double to) {
  double low = std::numeric_limits<double>::infinity(), high = -low;
  for (std::size_t k = 0; k < signal.time.size(); ++k)
    if (signal.time[k] >= from && signal.time[k] < to)
      low = std::min(low, signal.value[k]), high = std::max(high, signal.value[k]);
  return 0.5 * (high - low);
}

struct Ringing {
  double log_decrement;  // per period of the fundamental, between its 2nd and 9th period
  double budget_error;   // abs(E + D - E0) at the end, J per m
  double dissipated;     // D at the end, J per m
};

Ringing ring(double alpha) {
  const ks::Scene scene = ks::load_scene(case_path("column_oscillation"),
                                         {"end_time=0.3", "solver.bulk_viscosity=" + std::to_string(alpha)});
  ks::Simulation<2> sim(scene);
  ks::FloorPressure<2> floor(sim);
  const double initial_energy = sim.measures().total_energy();
  while (!sim.reached_end_time()) {
    sim.step();
    REQUIRE(sim.measures().blow_up_reason.empty());
    floor.sample(sim);
  }
  const double T = ks::quarter_wave_period(scene);
  const double early = amplitude_between(floor.signal(), 1.0 * T, 2.0 * T);
  const double late = amplitude_between(floor.signal(), 8.0 * T, 9.0 * T);
  return {std::log(early / late) / 7.0,
          std::abs(sim.measures().total_energy() + sim.dissipated_energy() - initial_energy),
          sim.dissipated_energy()};
}

}  // namespace

// Linear theory (materials/bulk_viscosity.h): rho u_tt = K_t u_yy + mu_b u_yyt damps the quarter-wave mode
// k = pi / (2 H) at the rate alpha c h k^2 / 2, a log decrement per period of alpha pi^2 h / (2 H). The
// engine's own damping of that mode (APIC, inviscid) is measured by the same run with alpha = 0 and taken
// off.
TEST_CASE("artificial bulk viscosity damps the column's ringing at the rate of linear theory",
          "[verification][materials]") {
  SingleThread single_thread;
  const ks::Scene scene = ks::load_scene(case_path("column_oscillation"));
  const double H = scene.bodies.front().max[1] - scene.bodies.front().min[1];
  constexpr double alpha = 0.5;
  const double expected = alpha * M_PI * M_PI * scene.cell_size / (2.0 * H);
  const Ringing without = ring(0.0), with = ring(alpha);
  INFO("log decrement per period: engine alone " << without.log_decrement << ", with alpha = " << alpha << " "
                                                 << with.log_decrement << ", theory adds " << expected);
  CHECK(with.log_decrement - without.log_decrement == Approx(expected).epsilon(0.05));
  // The energy the ringing lost is booked as dissipation: the budget error stays the engine's own.
  INFO("dissipated " << with.dissipated << " J/m; budget error " << with.budget_error << " J/m with it, "
                     << without.budget_error << " without");
  CHECK(with.budget_error < 0.02 * with.dissipated);
}
