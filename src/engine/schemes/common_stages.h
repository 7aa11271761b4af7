#pragma once
// The stages every explicit scheme shares, added to a list in their places: how a step starts, the stress
// with its scatter, the FLIP family's grid field, and how a step ends. Each remedy's stage is in the list
// only when the solver asks for it.
#include "engine/schemes/stage_list.h"
#include "engine/simulation/model.h"
#include "engine/stages/bin_and_sort.h"
#include "engine/stages/boundary_conditions.h"
#include "engine/stages/cell_averaged_j.h"
#include "engine/stages/flip_blend.h"
#include "engine/stages/grid_update.h"
#include "engine/stages/measures.h"
#include "engine/stages/nodal_pressure_smoothing.h"
#include "engine/stages/p2g.h"
#include "engine/stages/packing_correction.h"
#include "engine/stages/time_step.h"
#include "engine/stages/volume_stress.h"
#include "engine/stages/xpic.h"

namespace ks {

// dt, the particles binned (and now and then re-sorted), and the packing correction's over-fill of the
// particles where the step finds them.
template <int Dim>
void add_step_start(StageList<Dim>& list, const Model<Dim>& model) {
  list.serial("time_step", time_step<Dim>);
  list.serial("bin_and_sort", bin_and_sort<Dim>);
  if (model.packing_correction) list.serial("packing_overfill", packing_overfill<Dim>);
}

// V_p sigma_p of the state the step starts from, and P2G of mass, momentum and force. With nodal pressure
// smoothing the stress takes the smoothed pressure, which needs the step's nodal mass: mass and momentum
// are scattered first, the force after the stress.
template <int Dim>
void add_stress_and_p2g(StageList<Dim>& list, const Model<Dim>& model) {
  if (model.solver.stabilization == StabilizationKind::pressure_smoothing) {
    list.add(std::make_unique<P2G<Dim, P2GFields{.mass = true, .momentum = true}>>());
    list.serial("nodal_pressure_smoothing", nodal_pressure_smoothing<Dim>);
    list.team("volume_stress", Touches::particles, volume_stress<Dim>);
    list.add(std::make_unique<P2G<Dim, P2GFields{.force = true}>>(model.solver.force));
  } else {
    list.team("volume_stress", Touches::particles, volume_stress<Dim>);
    constexpr P2GFields all{.mass = true, .momentum = true, .force = true};
    list.add(std::make_unique<P2G<Dim, all>>(model.solver.force));
  }
}

// The grid update with the walls' conditions on its velocities, and the point where observers see the
// updated grid.
template <int Dim>
void add_grid_update(StageList<Dim>& list) {
  list.team("grid_update", Touches::grid, grid_update<Dim>);
  list.team("boundary_conditions", Touches::grid, boundary_conditions<Dim>);
  list.observe(StepPoint::after_grid_update);
}

// The grid field the FLIP family's G2P subtracts, where it is not v^n itself (FLIP): the blend's a v^n,
// XPIC's v^n - v*.
template <int Dim>
void add_flip_grid_field(StageList<Dim>& list, const Model<Dim>& model) {
  if (model.solver.transfer == TransferKind::blend) list.serial("flip_blend", flip_blend<Dim>);
  if (model.solver.transfer == TransferKind::xpic) list.serial("xpic", xpic<Dim>);
}

// The remedies that correct the moved particles, the clock, the measures of the new state.
template <int Dim>
void add_step_end(StageList<Dim>& list, const Model<Dim>& model) {
  if (model.packing_correction) list.serial("particle_shifting", particle_shifting<Dim>);
  if (model.cell_averaged_J) list.serial("cell_averaged_J", cell_averaged_J_update<Dim>);
  list.observe(StepPoint::after_g2p);
  list.serial("advance_clock", advance_clock<Dim>);
  list.team("clear_grid", Touches::grid, clear_grid<Dim>);
  list.add(measures_stage(model));
  list.observe(StepPoint::end_of_step);
}

}  // namespace ks
