#pragma once
// The step's size (docs/physics.md, "Time step"): fixed (solver.dt), or for the explicit integrator
// dt = CFL h / max(c + |v|) with c from the tangent bulk modulus (solver.wave_speed "tangent") or from K
// ("initial_K"), held under the explicit diffusion limits of the viscosity, rho h^2 / (2 d mu), and of the
// artificial bulk viscosity, h / (2 d alpha c_t); for the implicit integrator dt = CFL h / max |v| (the
// flow's), at most solver.dt_max, the viscous limit and the gravity waves' CFL h / sqrt(|g| D), D the
// water's depth (the highest particle's height above the domain's lowest point along gravity; no limit
// without gravity). The last steps are cut to land on the end time.
#include <algorithm>
#include <cmath>

#include "engine/simulation/model.h"

namespace ks {

// sqrt(|g| D), the speed of long gravity waves on water of the depth D of the state as it is (0 without
// gravity).
template <int Dim>
double gravity_wave_speed(const Model<Dim>& model) {
  return std::sqrt(model.gravity.norm() * model.measures.max_height);
}

// The step from the measures of the state as it is, before the end-time cut.
template <int Dim>
double regular_time_step(const Model<Dim>& model) {
  const SolverSpec& solver = model.solver;
  if (solver.fixed_dt) return *solver.fixed_dt;
  const double h = model.grid.h;
  if (model.implicit()) {  // the flow's and the gravity waves' CFL numbers, under the cap, and viscosity's
    double dt = solver.dt_max;
    if (model.measures.max_speed > 0.0) dt = std::min(dt, solver.cfl * h / model.measures.max_speed);
    if (const double wave = gravity_wave_speed(model); wave > 0.0) dt = std::min(dt, solver.cfl * h / wave);
    if (model.material.viscosity > 0.0)
      dt = std::min(dt, model.material.density * h * h / (2.0 * Dim * model.material.viscosity));
    return dt;
  }
  const double signal = solver.wave_speed == WaveSpeedKind::tangent
                            ? model.measures.max_signal_speed_tangent
                            : model.measures.max_signal_speed_initial_K;
  double dt = solver.cfl * h / signal;
  if (model.material.viscosity > 0.0)
    dt = std::min(dt, model.material.density * h * h / (2.0 * Dim * model.material.viscosity));
  if (solver.bulk_viscosity > 0.0)
    dt = std::min(dt, h / (2.0 * Dim * solver.bulk_viscosity * model.measures.max_signal_speed_tangent));
  return dt;
}

// The regular step `dt` cut to land on the end time, `remaining` away. No step much shorter than the
// others: a sliver of a last step would divide the transfer's own O(1) velocity change by a tiny dt, and the
// probes would read it as a huge acceleration (a false kick at the end time). When less than two steps
// remain, the last two share what is left.
inline double step_landing_on_end_time(double dt, double remaining) {
  if (remaining <= dt) return remaining;
  return remaining < 2.0 * dt ? 0.5 * remaining : dt;
}

// The step the next one takes.
template <int Dim>
double time_step_for_next(const Model<Dim>& model) {
  return step_landing_on_end_time(regular_time_step(model), model.end_time - model.clock.time);
}

// Stage: sets the step's dt, whether it was cut for the end time, its effective CFL number (dt times the
// true, tangent-modulus signal speed over h, whatever rule chose dt), the flow's and the gravity waves'.
template <int Dim>
void time_step(Model<Dim>& model) {
  const double regular = regular_time_step(model);
  model.dt = step_landing_on_end_time(regular, model.end_time - model.clock.time);
  model.cut_for_end_time = model.dt != regular;
  model.effective_cfl = model.dt * model.measures.max_signal_speed_tangent / model.grid.h;
  model.flow_cfl = model.dt * model.measures.max_speed / model.grid.h;
  model.gravity_wave_cfl = model.dt * gravity_wave_speed(model) / model.grid.h;
}

}  // namespace ks
