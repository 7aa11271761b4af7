#pragma once
// USL, update stress last (Bardenhagen 2002, "Energy conservation error in the material point method for
// solid mechanics", J. Comput. Phys. 180): the stress of the state the step starts from drives the grid
// update, and the particles move and deform with the updated grid velocity v^{n+1}, in one gather.
#include "engine/schemes/common_stages.h"
#include "engine/stages/g2p.h"

namespace ks {

template <int Dim>
StageList<Dim> usl_stages(const Model<Dim>& model) {
  constexpr G2PParts moving_and_deforming{.velocity = true, .position = true, .deformation = true};
  StageList<Dim> list;
  add_step_start(list, model);
  add_stress_and_p2g(list, model);
  list.observe(StepPoint::after_p2g);
  add_grid_update(list);
  add_flip_grid_field(list, model);
  list.serial(g2p_name<moving_and_deforming>(GridVelocity::updated, model.solver.force),
              [](Model<Dim>& m) { g2p<Dim, moving_and_deforming>(m, GridVelocity::updated); });
  add_step_end(list, model);
  return list;
}

}  // namespace ks
