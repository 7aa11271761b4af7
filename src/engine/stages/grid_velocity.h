#pragma once
// The nodal velocity of the scattered momentum, v_i = p_i / m_i, with the walls' mirror images
// (engine/boundary/symmetry_planes.h), into `velocity`: the start-of-step velocity v^n that USF deforms the
// particles with before it forms their stress, or MUSL's remapped velocity. A team stage.
#include <vector>

#include "engine/boundary/symmetry_planes.h"
#include "engine/simulation/model.h"

namespace ks {

template <int Dim>
void grid_velocity(Model<Dim>& model, TeamBarrier& barrier, std::vector<Vec<Dim>>& velocity) {
  Grid<Dim>& grid = model.grid;
  model.bins.for_each_own_active_node(
      grid, [&](int i) { velocity[i] = velocity_from_momentum(grid.momentum[i], grid.mass[i]); });
  barrier.wait();
  mirror_into_ghosts_by_team(grid, model.bins, barrier, velocity);
}

// MUSL's remap starts from an empty momentum field on the nodes this step touched.
template <int Dim>
void clear_nodal_momentum(Model<Dim>& model, TeamBarrier&) {
  model.bins.for_each_own_active_node(model.grid, [&](int i) { model.grid.momentum[i].setZero(); });
}

}  // namespace ks
