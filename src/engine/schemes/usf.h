#pragma once
// USF, update stress first (Bardenhagen 2002): the particles deform with the grid velocity of the scattered
// momentum, v^n, and the stress of that deformed state drives the grid update; then they move with v^{n+1}.
#include <string>

#include "engine/schemes/common_stages.h"
#include "engine/stages/deformation_update.h"
#include "engine/stages/g2p.h"
#include "engine/stages/grid_velocity.h"

namespace ks {

template <int Dim>
StageList<Dim> usf_stages(const Model<Dim>& model) {
  constexpr G2PParts moving{.velocity = true, .position = true};
  StageList<Dim> list;
  add_step_start(list, model);
  list.add(std::make_unique<P2G<Dim, P2GFields{.mass = true, .momentum = true}>>());
  list.team("grid_velocity (v^n)", Touches::grid,
            [](Model<Dim>& m, TeamBarrier& barrier) { grid_velocity(m, barrier, m.grid.velocity); });
  list.serial(std::string("deformation_update with v^n") + gradient_note(model.solver.force),
              [](Model<Dim>& m) { deformation_update(m, GridVelocity::start_of_step); });
  if (model.solver.stabilization == StabilizationKind::pressure_smoothing)
    list.serial("nodal_pressure_smoothing", nodal_pressure_smoothing<Dim>);
  list.team("volume_stress", Touches::particles, volume_stress<Dim>);
  list.add(std::make_unique<P2G<Dim, P2GFields{.force = true}>>(model.solver.force));
  list.observe(StepPoint::after_p2g);
  add_grid_update(list);
  add_flip_grid_field(list, model);
  list.serial(g2p_name<moving>(GridVelocity::updated, model.solver.force),
              [](Model<Dim>& m) { g2p<Dim, moving>(m, GridVelocity::updated); });
  add_step_end(list, model);
  return list;
}

}  // namespace ks
