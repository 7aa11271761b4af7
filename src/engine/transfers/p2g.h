#pragma once
// Particle-to-grid transfers. One function, instantiated per kernel, per set of fields the scheme needs at
// this stage (mass, momentum, force) and per force form, so the scheme chooses once per stage.
//   mass      m_i = sum_p w_ip m_p
//   momentum  p_i = sum_p w_ip m_p (v_p + C_p (x_i - x_p))   (C_p = 0 unless APIC; Jiang et al. 2015, eq. 11)
//   force     f_i = sum_p (w_ip m_p g - V_p sigma_p g_ip), with g_ip the kernel's gradient grad w_ip, or
//             MLS-MPM's w_ip D_p^-1 (x_i - x_p) with APIC's inertia D_p (Hu et al. 2018; B-splines only),
//             the moving-least-squares approximation of grad w_ip, exact on affine fields
//             (docs/physics.md, section 5.2)
// The scatter runs through ParticleBins' coloured tiles: deterministic for any thread count.
#include <utility>
#include <vector>

#include "engine/executor/parallel_region.h"
#include "engine/executor/particle_bins.h"
#include "engine/executor/team_barrier.h"
#include "engine/kernels/stencil.h"
#include "engine/scene/scene.h"
#include "engine/state/grid.h"
#include "engine/state/particles.h"

namespace ks {

// g_ip of the force form `Force` at one node, from its weight, weight gradient and x_i - x_p.
template <ForceKind Force, class Kernel, int Dim>
[[gnu::always_inline]] inline Vec<Dim> stress_force_direction(double w, const Vec<Dim>& grad_w,
                                                             const Vec<Dim>& dx, double inv_h) {
  if constexpr (Force == ForceKind::mls)
    return (w * constant_inverse_inertia<Kernel>(inv_h)) * dx;
  else
    return grad_w;
}

// The fields a scatter forms (designated initializers: P2GFields{.mass = true, .momentum = true}).
struct P2GFields {
  bool mass = false, momentum = false, force = false;
};

// Calls f(particle, its stencil) for every particle, through ParticleBins' coloured tiles (deterministic
// for any thread count), each tile's stencils formed a batch ahead of their node loops (StencilsAhead); by
// every thread of a parallel region, `pass` from bins.begin_colored_pass() (ParticleBins).
template <int Dim, class Kernel, class F>
void for_each_stencil_colored_by_team(const Kernel& kernel, const Particles<Dim>& particles,
                                      const ParticleBins<Dim>& bins, const Grid<Dim>& grid,
                                      std::uint32_t pass, F&& f) {
  const double h = grid.h, inv_h = 1.0 / grid.h;
  const IVec<Dim> cells = grid.cells;
  bins.tiles_colored_by_team(pass, [&](const std::uint32_t* tile_particles, std::ptrdiff_t count) {
    const auto particle_of = [tile_particles](std::ptrdiff_t k) { return tile_particles[k]; };
    StencilsAhead<Dim, Kernel, decltype(particle_of)> stencils(kernel, particles.position, h, inv_h, cells,
                                                               particle_of, 0, count);
    for (std::ptrdiff_t k = 0; k < count; ++k) f(tile_particles[k], stencils[k]);
  });
}

// The same in a parallel region of its own.
template <int Dim, class Kernel, class F>
void for_each_stencil_colored(const Kernel& kernel, const Particles<Dim>& particles,
                              const ParticleBins<Dim>& bins, const Grid<Dim>& grid, F&& f) {
  const std::uint32_t pass = bins.begin_colored_pass();
  parallel_region([&] { for_each_stencil_colored_by_team(kernel, particles, bins, grid, pass, f); });
}

// P2G of the fields named, by every thread of a parallel region (`pass` as above); with `Apic` the
// momentum takes APIC's affine part m_p C_p (x_i - x_p); the stress acts through g_ip of `Force`. Ends
// without a barrier.
template <int Dim, class Kernel, bool Apic, P2GFields Fields, ForceKind Force = ForceKind::gradient>
void p2g_by_team(const Kernel& kernel, const Particles<Dim>& particles,
                 const std::vector<Mat<Dim>>& volume_stress, const Vec<Dim>& gravity,
                 const ParticleBins<Dim>& bins, Grid<Dim>& grid, std::uint32_t pass) {
  double* const mass_data = grid.mass.data();
  Vec<Dim>* const momentum_data = grid.momentum.data();
  Vec<Dim>* const force_data = grid.force.data();
  const double inv_h = 1.0 / grid.h;
  for_each_stencil_colored_by_team(
      kernel, particles, bins, grid, pass, [&](std::uint32_t p, const Stencil<Dim, Kernel>& stencil) {
        // Local copies of the array addresses: the vector stores below may alias anything (Eigen's SIMD
        // types), and a pointer read through the closure would be reloaded after every node.
        double* const nodal_mass = mass_data;
        Vec<Dim>* const nodal_momentum = momentum_data;
        Vec<Dim>* const nodal_force = force_data;
        const int base = grid.index(stencil.base);
        const int row_stride = grid.stride[1];
        const double m = particles.mass[p];
        const Vec<Dim> mv = m * particles.velocity[p];
        const Vec<Dim> mg = m * gravity;
        constexpr bool mls = Fields.force && Force == ForceKind::mls;
        Mat<Dim> mC = Mat<Dim>::Zero(), Vsigma = Mat<Dim>::Zero();
        if constexpr (Apic) mC = m * particles.affine[p];
        if constexpr (Fields.force) Vsigma = volume_stress[p];
        if constexpr (Dim == 2) {
          // The tensor product factored by axis: per-row terms are formed once, so a node costs a few
          // vector updates (this loop is most of the step's cost).
          constexpr int N = Kernel::support;
          Vec<2> affine_x[N], mls_stress_x[N];
          if constexpr (Apic)
            for (int a = 0; a < N; ++a) affine_x[a] = mC.col(0) * stencil.dist[0][a];
          // MLS: -V sigma D^-1 (x_i - x_p) = S_x dist_a + S_y dist_b with S = -D^-1 V sigma, the form of the
          // affine momentum.
          Mat<2> mls_stress = Mat<2>::Zero();
          if constexpr (mls) {
            mls_stress = -constant_inverse_inertia<Kernel>(inv_h) * Vsigma;
            for (int a = 0; a < N; ++a) mls_stress_x[a] = mls_stress.col(0) * stencil.dist[0][a];
          }
          for (int b = 0; b < N; ++b) {
            const double wb = stencil.w[1][b];
            Vec<2> momentum_b = mv;
            if constexpr (Apic) momentum_b += mC.col(1) * stencil.dist[1][b];
            // -V sigma grad w with grad w = (dw_a w_b, w_a dw_b): the row's factors w_b, dw_b go in here.
            const Vec<2> stress_x = Vsigma.col(0) * wb;
            const Vec<2> stress_y = Vsigma.col(1) * stencil.dw[1][b];
            Vec<2> force_b = mg;
            if constexpr (mls) force_b += mls_stress.col(1) * stencil.dist[1][b];
            const int row = base + b * row_stride;
            for (int a = 0; a < N; ++a) {
              const int i = row + a;
              const double w = stencil.w[0][a] * wb;
              if constexpr (Fields.mass) nodal_mass[i] += w * m;
              if constexpr (Fields.momentum) {
                if constexpr (Apic)
                  nodal_momentum[i] += w * (momentum_b + affine_x[a]);
                else
                  nodal_momentum[i] += w * momentum_b;
              }
              if constexpr (mls)
                nodal_force[i] += w * (force_b + mls_stress_x[a]);
              else if constexpr (Fields.force)
                nodal_force[i] += w * mg - (stress_x * stencil.dw[0][a] + stress_y * stencil.w[0][a]);
            }
          }
        } else {
          stencil.for_each_node(
              grid.stride, [&](int offset, double w, const Vec<Dim>& grad_w, const Vec<Dim>& dx) {
                const int i = base + offset;
                if constexpr (Fields.mass) nodal_mass[i] += w * m;
                if constexpr (Fields.momentum) nodal_momentum[i] += w * (mv + mC * dx);
                if constexpr (Fields.force)
                  nodal_force[i] += w * mg - Vsigma * stress_force_direction<Force, Kernel>(w, grad_w, dx, inv_h);
              });
        }
      });
}

// The same in a parallel region of its own.
template <int Dim, class Kernel, bool Apic, P2GFields Fields, ForceKind Force = ForceKind::gradient>
void p2g(const Kernel& kernel, const Particles<Dim>& particles, const std::vector<Mat<Dim>>& volume_stress,
         const Vec<Dim>& gravity, const ParticleBins<Dim>& bins, Grid<Dim>& grid) {
  const std::uint32_t pass = bins.begin_colored_pass();
  parallel_region([&] {
    p2g_by_team<Dim, Kernel, Apic, Fields, Force>(kernel, particles, volume_stress, gravity, bins, grid,
                                                  pass);
  });
}

// Scatters a mass-weighted particle field (scalars or vectors): s_i = sum_p w_ip m_p q_p (nodal pressure
// smoothing, XPIC's S+ S products).
template <int Dim, class Kernel, class T>
void p2g_mass_weighted(const Kernel& kernel, const Particles<Dim>& particles, const std::vector<T>& q,
                       const ParticleBins<Dim>& bins, const Grid<Dim>& grid, std::vector<T>& nodal) {
  for_each_stencil_colored(
      kernel, particles, bins, grid, [&](std::uint32_t p, const Stencil<Dim, Kernel>& stencil) {
        T* const nodal_data = nodal.data();  // a local copy: the stores may alias the vector's pointer
        const int base = grid.index(stencil.base);
        const T mq = particles.mass[p] * q[p];
        if constexpr (Dim == 2) {
          for (int b = 0; b < Kernel::support; ++b) {
            const int row = base + b * grid.stride[1];
            for (int a = 0; a < Kernel::support; ++a)
              nodal_data[row + a] += (stencil.w[0][a] * stencil.w[1][b]) * mq;
          }
        } else {
          stencil.for_each_node(grid.stride, [&](int offset, double w, const Vec<Dim>&, const Vec<Dim>&) {
            nodal_data[base + offset] += w * mq;
          });
        }
      });
}

}  // namespace ks
