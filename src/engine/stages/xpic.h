#pragma once
// XPIC(m), the extended PIC of Hammerquist & Nairn (2017, "A new method for material point method particle
// updates that reduces noise and enhances stability", CMAME 318): the grid field the G2P subtracts is
// d = v^n - v*, with
//   v* = sum_{k=1}^m (-1)^(k+1) v^(k),  v^(1) = m v^n,  v^(k) = (m - k + 1)/k S+S v^(k-1),
//   S+S v = sum_p (m_p S_ip / m_i) sum_j S_jp v_j,
// so that v_p = S (v* + dt a): XPIC(1), v* = v^n, is PIC, and larger m removes more of the null-space noise.
#include <utility>

#include "engine/boundary/symmetry_planes.h"
#include "engine/simulation/model.h"
#include "engine/transfers/g2p.h"
#include "engine/transfers/p2g.h"

namespace ks {

template <int Dim>
void xpic(Model<Dim>& model) {
  Grid<Dim>& grid = model.grid;
  const ParticleBins<Dim>& bins = model.bins;
  const int m = model.solver.xpic_order;
  std::vector<Vec<Dim>>& v_star = grid.velocity_aux;
  bins.for_each_active_node(grid, [&](int i) {
    v_star[i] = m * grid.velocity[i];
    if (m > 1) model.xpic_previous[i] = v_star[i];
  });
  double sign = -1.0;
  for (int k = 2; k <= m; ++k) {
    std::visit(
        [&](const auto& kernel) {
          g2p_interpolate(kernel, model.xpic_previous, grid, model.particles, bins.particle_bounds(),
                          model.xpic_particle);
          bins.for_each_active_node(grid, [&](int i) { model.xpic_next[i].setZero(); });
          p2g_mass_weighted(kernel, model.particles, model.xpic_particle, bins, grid, model.xpic_next);
        },
        model.kernel);
    fold_into_domain(grid, bins, model.xpic_next);
    const double scale = static_cast<double>(m - k + 1) / k;
    bins.for_each_active_node(grid, [&](int i) {
      const double mass = grid.mass[i];
      model.xpic_next[i] = mass > 0.0 ? Vec<Dim>((scale / mass) * model.xpic_next[i]) : Vec<Dim>::Zero();
      v_star[i] += sign * model.xpic_next[i];
    });
    mirror_into_ghosts(grid, bins, model.xpic_next);
    std::swap(model.xpic_previous, model.xpic_next);
    sign = -sign;
  }
  bins.for_each_active_node(grid, [&](int i) { v_star[i] = grid.velocity[i] - v_star[i]; });
  mirror_into_ghosts(grid, bins, v_star);
}

}  // namespace ks
