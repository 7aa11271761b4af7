#pragma once
// Nodal pressure smoothing against the cell-scale checkerboard: the particle pressures projected onto the
// nodal basis and back, P_i = sum_p w_ip m_p P_p / m_i, then P_p <- sum_i w_ip P_i; the stress of the step
// takes the smoothed pressure (stages/volume_stress.h). Needs the step's nodal mass.
#include "engine/boundary/symmetry_planes.h"
#include "engine/simulation/model.h"
#include "engine/transfers/g2p.h"
#include "engine/transfers/p2g.h"

namespace ks {

template <int Dim>
void nodal_pressure_smoothing(Model<Dim>& model) {
  Grid<Dim>& grid = model.grid;
  const Particles<Dim>& particles = model.particles;
  eos_pressures(model.eos, particles.J, model.pressure);
  std::visit(
      [&](const auto& kernel) {
        p2g_mass_weighted(kernel, particles, model.pressure, model.bins, grid, grid.scalar);
      },
      model.kernel);
  fold_into_domain(grid, model.bins, grid.scalar);
  model.bins.for_each_active_node(grid, [&](int i) {
    const double m = grid.mass[i];
    grid.scalar[i] = m > 0.0 ? grid.scalar[i] / m : 0.0;
  });
  mirror_into_ghosts(grid, model.bins, grid.scalar);
  std::visit(
      [&](const auto& kernel) {
        g2p_interpolate(kernel, grid.scalar, grid, particles, model.bins.particle_bounds(),
                        model.smoothed_pressure);
      },
      model.kernel);
}

}  // namespace ks
