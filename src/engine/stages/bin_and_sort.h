#pragma once
// Bin and sort: the particles are counted into tiles of 4^d cells (engine/executor/particle_bins.h), which
// gives the scatter its deterministic colouring, the node tiles this step touches and the threads' shares
// of the work; every solver.sort_interval steps the particle arrays themselves are re-sorted into tile
// order, so that a tile's particles sit together in memory (PB-MPM's bukkitizeParticles, kept apart from
// the physics as here). V_p sigma_p, when current, moves with the particles.
#include "engine/simulation/model.h"

namespace ks {

template <int Dim>
void bin_and_sort(Model<Dim>& model) {
  model.bins.build(model.particles.position, model.grid);
  if (model.clock.step % model.solver.sort_interval != 0) return;
  if (model.volume_stress_current)
    model.particles.permute(model.bins.order(), model.volume_stress);
  else
    model.particles.permute(model.bins.order());
  ++model.resorts;
  model.bins.reset_order_to_identity();
}

}  // namespace ks
