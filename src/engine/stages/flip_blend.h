#pragma once
// The PIC/FLIP blend's grid field: v_p <- a v_p + sum_i w_ip (v_i^{n+1} - a v_i^n) is FLIP's update with a
// times the old velocity subtracted, so the G2P subtracts d_i = a v_i^n (solver.flip_fraction a; a = 1 is
// FLIP, a = 0 PIC), formed here with the walls' mirror images.
#include "engine/boundary/symmetry_planes.h"
#include "engine/simulation/model.h"

namespace ks {

template <int Dim>
void flip_blend(Model<Dim>& model) {
  Grid<Dim>& grid = model.grid;
  const double a = model.solver.flip_fraction;
  model.bins.for_each_active_node(grid, [&](int i) { grid.velocity_aux[i] = a * grid.velocity[i]; });
  mirror_into_ghosts(grid, model.bins, grid.velocity_aux);
}

}  // namespace ks
