#pragma once
// The measures of the state a step has reached (engine/state/state_measures.h: energies, J range, speeds,
// the signal speed that sets the next dt, the first sign of a blow-up); with them, V_p sigma_p for the next
// step when the scheme's stress is that of the state a step starts from (Model::measures_form_stress), so
// that the EOS is evaluated once a particle and step; and the dissipated energy, dt times the new state's
// dissipation rate; and, every model.state_digest_interval steps, the digests of the state hash's blocks
// (engine/state/state_hash.h), each taken as the pass leaves it. A team stage over the particles.
#include <optional>

#include "engine/schemes/stage_list.h"
#include "engine/simulation/model.h"

namespace ks {

template <int Dim>
MeasureInputs measure_inputs(const Model<Dim>& model) {
  return {.rho0 = model.material.density,
          .viscosity = model.material.viscosity,
          .bulk_alpha_h = model.solver.bulk_viscosity * model.grid.h,
          .K = model.material.K,
          .initial_K_signal = model.solver.wave_speed == WaveSpeedKind::initial_K,
          .pressure_in_stress = model.pressure_in_stress};
}

// The measures of the state as it is, in a region of their own (a run's start, a restored state).
template <int Dim>
void refresh_measures(Model<Dim>& model) {
  std::vector<Mat<Dim>>* stress = model.measures_form_stress ? &model.volume_stress : nullptr;
  model.measures = std::visit(
      [&](const auto& eos) {
        return measure_state(model.particles, eos, measure_inputs(model), model.gravity, model.domain_size,
                             stress, model.bins.particle_bounds());
      },
      model.eos);
  model.volume_stress_current = model.measures_form_stress;
}

template <int Dim, class Eos>
class Measures final : public TeamStage<Dim> {
 public:
  Measures() : TeamStage<Dim>("measures", Touches::particles) {}

  void prepare(Model<Dim>& model) override {
    pass_.prepare(model.particles, model.bins.particle_bounds(), stress(model));
    const std::int64_t every = model.state_digest_interval;
    digesting_ = every > 0 && model.clock.step % every == 0;
    if (digesting_) model.state_digests.prepare(model.particles);
  }
  void team(Model<Dim>& model, TeamBarrier&) override {
    pass_.by_team(model.particles, std::get<Eos>(model.eos), measure_inputs(model), model.gravity,
                  model.domain_size, stress(model), digesting_ ? &model.state_digests : nullptr);
  }
  void finish(Model<Dim>& model) override {
    model.state_digested = digesting_;
    model.measures = pass_.result(model.particles);
    model.volume_stress_current = model.measures_form_stress;
    model.dissipated_energy += model.dt * model.measures.dissipation_rate;
  }

 private:
  static std::vector<Mat<Dim>>* stress(Model<Dim>& model) {
    return model.measures_form_stress ? &model.volume_stress : nullptr;
  }
  MeasurePass<Dim, Eos> pass_;
  bool digesting_ = false;
};

template <int Dim>
std::unique_ptr<TeamStage<Dim>> measures_stage(const Model<Dim>& model) {
  return std::visit(
      [](const auto& eos) -> std::unique_ptr<TeamStage<Dim>> {
        return std::make_unique<Measures<Dim, std::decay_t<decltype(eos)>>>();
      },
      model.eos);
}

// The scattered fields of the nodes touched this step, cleared for the next scatter (the measures read
// particles only, so the two share a region without a barrier). A team stage.
template <int Dim>
void clear_grid(Model<Dim>& model, TeamBarrier&) {
  Grid<Dim>& grid = model.grid;
  const bool scalar = !grid.scalar.empty();
  model.bins.for_each_own_active_node(grid, [&](int i) {
    grid.mass[i] = 0.0;
    grid.momentum[i].setZero();
    grid.force[i].setZero();
    if (scalar) grid.scalar[i] = 0.0;
  });
}

// t += dt: the step is taken.
template <int Dim>
void advance_clock(Model<Dim>& model) {
  model.clock.time += model.dt;
  model.clock.last_dt = model.dt;
  ++model.clock.step;
}

}  // namespace ks
