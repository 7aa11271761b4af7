#pragma once
// The implicit pressure integrator (solver.integrator "implicit_pressure"; docs/physics.md): a USL step
// whose pressure is not the EOS's at the particles but the solution of the backward-Euler continuity
// equation on the MAC cells (stages/pressure_solve.h), so that the step is bound by the flow's speed, not
// by the sound's. The grid update takes gravity and the viscous stress (u*); the pressure solve and its
// correction make v^{n+1}; the particles take their pressure from the solve and their J from the EOS.
#include "engine/schemes/common_stages.h"
#include "engine/stages/cell_fields.h"
#include "engine/stages/g2p.h"
#include "engine/stages/particle_pressure.h"
#include "engine/stages/pressure_correction.h"
#include "engine/stages/pressure_solve.h"

namespace ks {

template <int Dim>
StageList<Dim> implicit_pressure_stages(const Model<Dim>& model) {
  constexpr G2PParts moving_and_deforming{.velocity = true, .position = true, .deformation = true};
  StageList<Dim> list;
  add_step_start(list, model);
  // The stress without its pressure; gravity at the nodes, where the solve's pressure balances it.
  list.team("volume_stress", Touches::particles, volume_stress<Dim>);
  list.add(std::make_unique<P2G<Dim, P2GFields{.mass = true, .momentum = true, .force = true}>>(
      model.solver.force, BodyForce::at_nodes));
  list.observe(StepPoint::after_p2g);
  list.team("grid_update with gravity", Touches::grid, grid_update_with_gravity<Dim>);
  list.team("boundary_conditions", Touches::grid, boundary_conditions<Dim>);
  list.serial("cell_fields", cell_fields<Dim>);
  list.serial("pressure_solve", pressure_solve<Dim>);
  list.serial("pressure_correction", pressure_correction<Dim>);
  list.team("boundary_conditions", Touches::grid, boundary_conditions<Dim>);
  list.observe(StepPoint::after_grid_update);
  list.serial("particle_pressure", particle_pressure<Dim>);
  add_flip_grid_field(list, model);
  list.serial(g2p_name<moving_and_deforming>(GridVelocity::updated, model.solver.force),
              [](Model<Dim>& m) { g2p<Dim, moving_and_deforming>(m, GridVelocity::updated); });
  list.serial("J_from_pressure", J_from_pressure<Dim>);
  add_step_end(list, model);
  return list;
}

}  // namespace ks
