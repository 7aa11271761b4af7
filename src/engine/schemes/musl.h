#pragma once
// MUSL, modified update stress last (Sulsky, Zhou & Schreyer 1995, Comput. Phys. Commun. 87): as USL,
// but the particles deform with the grid velocity of their updated momenta, mapped back to the grid at
// the positions the step started from, which filters the grid's noise out of the deformation.
#include "engine/schemes/common_stages.h"
#include "engine/stages/g2p.h"
#include "engine/stages/grid_velocity.h"

namespace ks {

template <int Dim>
StageList<Dim> musl_stages(const Model<Dim>& model) {
  constexpr G2PParts new_velocity{.velocity = true};
  constexpr G2PParts moving_and_deforming{.position = true, .deformation = true};
  StageList<Dim> list;
  add_step_start(list, model);
  add_stress_and_p2g(list, model);
  list.observe(StepPoint::after_p2g);
  add_grid_update(list);
  add_flip_grid_field(list, model);
  list.serial(g2p_name<new_velocity>(GridVelocity::updated, model.solver.force),
              [](Model<Dim>& m) { g2p<Dim, new_velocity>(m, GridVelocity::updated); });
  // The remap: the updated particle momenta back to the grid, and their velocity.
  list.team("clear_nodal_momentum", Touches::grid, clear_nodal_momentum<Dim>);
  list.add(std::make_unique<P2G<Dim, P2GFields{.momentum = true}>>());
  list.team("grid_velocity (remapped)", Touches::grid,
            [](Model<Dim>& m, TeamBarrier& barrier) { grid_velocity(m, barrier, m.grid.velocity_aux); });
  list.serial(g2p_name<moving_and_deforming>(GridVelocity::remapped, model.solver.force),
              [](Model<Dim>& m) { g2p<Dim, moving_and_deforming>(m, GridVelocity::remapped); });
  add_step_end(list, model);
  return list;
}

}  // namespace ks
