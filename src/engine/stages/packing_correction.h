#pragma once
// Packing correction: keeps the particles' spacing consistent with the volumes they carry.
//
// Why: J is integrated from the grid's velocity divergence, which does not see particles bunching
// inside its stencils. In the dam break the particles of the floor layer come to fill 1.6 times less
// space than their volumes J V0 claim while J stays near 1, and the layer's pressure settles at half
// the column weight (reports/kinematic-anomaly.md, "the packing drift"). The mismatch is measured on
// the grid by the volume fraction the particles claim,
//   phi_i = sum_p w_ip J_p V0_p / h^d,
// which is 1 in a uniformly filled region whatever its compression (also at a wall: the walls' images
// fill the stencils there), above 1 where particles are packed closer than their volumes allow and
// below 1 at a free surface. Each step the particles are shifted down the gradient of the over-fill
// e_i = max(phi_i - 1, 0), as SPH's particle shifting moves particles down the gradient of their
// concentration (Xu, Stansby & Laurence 2009; Lind et al. 2012):
//   x_p <- x_p - beta min(CFL_eff, 1) h^2 grad e(x_p),   grad e(x_p) = sum_i e_i grad w_ip,
// min(CFL_eff, 1) h = min(c dt, h), the distance a pressure wave covers in the step, so the over-fill
// relaxes at about beta c, as the pressure of an honest J would relieve it. Velocities, J and masses
// are unchanged (momentum is conserved); a free surface (e = 0) and a regular lattice are left alone.
// Explicit, so beta stays below about 1 (the shift is a diffusion of e with coefficient beta c h).
// The over-fill is mirrored into the ghosts (an even field), so no shift crosses a wall.
// With fill_gaps (solver.packing_fill_gaps) e_i = phi_i - 1 is kept signed inside the fluid, so that the
// particles are also drawn into gaps, where they fill less than their volumes (at K of 1.5 MPa and more
// the dam break's interior ends up filled to 0.94-0.96 with the over-fill alone, and the pressure that
// holds such a spread arrangement up is off by the same fraction).
#include <algorithm>
#include <cmath>
#include <vector>

#include "engine/boundary/symmetry_planes.h"
#include "engine/executor/parallel_region.h"
#include "engine/executor/particle_bins.h"
#include "engine/kernels/stencil.h"
#include "engine/state/grid.h"
#include "engine/state/particles.h"
#include "engine/transfers/p2g.h"

namespace ks {

template <int Dim>
struct Model;

template <int Dim>
class PackingCorrection {
 public:
  PackingCorrection(const Grid<Dim>& grid, double beta, bool fill_gaps)
      : beta_(beta), fill_gaps_(fill_gaps), overfill_(grid.node_count(), 0.0) {
    if (fill_gaps_) fill_.assign(grid.node_count(), 0.0);
  }

  std::size_t particle_bytes() const { return volume_per_mass_.capacity() * sizeof(double); }
  std::size_t grid_bytes() const { return (overfill_.capacity() + fill_.capacity()) * sizeof(double); }

  // The over-fill e_i of the particles at their start-of-step positions (the bins' order).
  template <class Kernel>
  void measure(const Kernel& kernel, const Particles<Dim>& particles, const ParticleBins<Dim>& bins,
               const Grid<Dim>& grid) {
    const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(particles.size());
    volume_per_mass_.resize(n);
    parallel_region([&] {
#pragma omp for schedule(static)
      for (std::ptrdiff_t p = 0; p < n; ++p)
        volume_per_mass_[p] = particles.J[p] * particles.reference_volume[p] / particles.mass[p];
    });
    p2g_mass_weighted(kernel, particles, volume_per_mass_, bins, grid, overfill_);
    fold_into_domain(grid, bins.active_range(), overfill_);
    const double cell_volume = std::pow(grid.h, Dim);
    if (!fill_gaps_) {
      bins.for_each_active_node(
          grid, [&](int i) { overfill_[i] = std::max(overfill_[i] / cell_volume - 1.0, 0.0); });
      mirror_into_ghosts(grid, bins.active_range(), overfill_);
      return;
    }
    // phi - 1 everywhere first (fill_), then the signed misfit where every node within two of it is at
    // least half full (inside the fluid, walls' images included), the over-fill alone elsewhere: phi falls
    // from 1 to 0 over the two node rows at a free surface, which is under-filled by nature and must not
    // be pulled in (with the 3 x 3 neighbours alone the row below the surface row would be).
    bins.for_each_active_node(grid, [&](int i) { fill_[i] = overfill_[i] / cell_volume - 1.0; });
    mirror_into_ghosts(grid, bins.active_range(), fill_);
    constexpr int neighbours = Dim == 2 ? 25 : 125;
    int offsets[neighbours];  // of the nodes within two along every axis
    for (int k = 0; k < neighbours; ++k) {
      offsets[k] = 0;
      for (int d = 0, rest = k; d < Dim; ++d, rest /= 5) offsets[k] += (rest % 5 - 2) * grid.stride[d];
    }
    bins.for_each_active_node(grid, [&](int i) {
      bool inside = grid.is_physical(grid.node_of(i));
      for (int k = 0; inside && k < neighbours; ++k) inside = fill_[i + offsets[k]] >= -0.5;
      overfill_[i] = inside ? fill_[i] : std::max(fill_[i], 0.0);
    });
    mirror_into_ghosts(grid, bins.active_range(), overfill_);
  }

  // Shifts the particles (at their end-of-step positions) down the over-fill's gradient, then clears
  // the nodes the measure wrote.
  template <class Kernel>
  void shift(const Kernel& kernel, double effective_cfl, const ParticleBins<Dim>& bins, const Grid<Dim>& grid,
             Particles<Dim>& particles) {
    const double scale = beta_ * std::min(effective_cfl, 1.0) * grid.h * grid.h;
    const double* const overfill = overfill_.data();  // a local copy: the position stores may alias it
    for_each_stencil_in_order(
        kernel, particles.position, grid.h, grid.cells, static_cast<std::ptrdiff_t>(particles.size()),
        bins.particle_bounds(), [&](std::ptrdiff_t p, const Stencil<Dim, Kernel>& stencil) {
          const int base = grid.index(stencil.base);
          Vec<Dim> gradient = Vec<Dim>::Zero();
          stencil.for_each_node(grid.stride,
                                [&](int offset, double, const Vec<Dim>& grad_w, const Vec<Dim>&) {
                                  gradient += overfill[base + offset] * grad_w;
                                });
          particles.position[p] -= scale * gradient;
        });
    bins.for_each_active_node(grid, [&](int i) { overfill_[i] = 0.0; });
    if (fill_gaps_) bins.for_each_active_node(grid, [&](int i) { fill_[i] = 0.0; });
  }

 private:
  double beta_;
  bool fill_gaps_;
  std::vector<double> volume_per_mass_;  // J V0 / m per particle: the scatter weighs it by mass
  std::vector<double> overfill_;         // per node
  std::vector<double> fill_;             // phi - 1 per node (fill_gaps only)
};

// Stages: the over-fill of the start-of-step packing (before P2G), and the shift of the moved particles
// down its gradient (after G2P).
template <int Dim>
void packing_overfill(Model<Dim>& model) {
  std::visit(
      [&](const auto& kernel) {
        model.packing_correction->measure(kernel, model.particles, model.bins, model.grid);
      },
      model.kernel);
}
template <int Dim>
void particle_shifting(Model<Dim>& model) {
  std::visit(
      [&](const auto& kernel) {
        model.packing_correction->shift(kernel, model.effective_cfl, model.bins, model.grid, model.particles);
      },
      model.kernel);
}

}  // namespace ks
