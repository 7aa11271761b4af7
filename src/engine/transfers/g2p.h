#pragma once
// Grid-to-particle transfers, instantiated per kernel, velocity rule, deformation rule and the parts a
// scheme needs at this stage:
//   velocity     PIC  v_p = sum_i w_ip v_i
//                FLIP family  v_p = a v_p + sum_i w_ip (v_i - d_i), with d_i prepared on the grid:
//                  FLIP a = 1, d = v^n;  blend a = alpha, d = alpha v^n;  XPIC(m) a = 0, d = v^n - v*
//                  (Hammerquist & Nairn 2017: v_p = S (v* + dt a), so XPIC(1), v* = v^n, is PIC)
//                APIC v_p = sum_i w_ip v_i, C_p = B_p D_p^-1, B_p = sum_i w_ip v_i (x_i - x_p)^T
//   position     x_p += dt sum_i w_ip v_i
//   deformation  L_p = sum_i v_i (grad w_ip)^T from a velocity field the scheme names, or under MLS-MPM
//                (Hu et al. 2018) L_p = sum_i w_ip v_i (x_i - x_p)^T D_p^-1, APIC's C_p of that field (the
//                moving-least-squares gradient; B-splines only), then the deformation update of
//                engine/transfers/deformation_update.h (J, F or F_exp2)
#include <span>
#include <vector>

#include "engine/kernels/stencil.h"
#include "engine/scene/scene.h"
#include "engine/state/grid.h"
#include "engine/state/particles.h"
#include "engine/transfers/deformation_update.h"

namespace ks {

enum class VelocityRule { pic, flip_family, apic };

// The parts a G2P updates (designated initializers: G2PParts{.velocity = true, .position = true}).
struct G2PParts {
  bool velocity = false, position = false, deformation = false;
};

template <int Dim>
struct G2PFields {
  const std::vector<Vec<Dim>>* motion = nullptr;       // v^{n+1}: velocity rule and position update
  const std::vector<Vec<Dim>>* subtract = nullptr;     // d_i of the FLIP family
  const std::vector<Vec<Dim>>* deformation = nullptr;  // velocity whose gradient deforms the particles
  double flip_weight = 1.0;                            // a of the FLIP family
  std::vector<Mat<Dim>>* velocity_gradient = nullptr;  // where L_p goes, if anywhere (viscosity, probes)
  std::vector<Mat<Dim>>* observed_F = nullptr;         // F for probes, J schemes: F <- (I + dt L) F
  std::span<const std::ptrdiff_t> particle_bounds;     // the threads' shares (ParticleBins), or equal ones
};

namespace detail {

template <int Dim>
struct G2PSums {
  Vec<Dim> v_pic = Vec<Dim>::Zero();   // sum w v (motion field)
  Vec<Dim> v_flip = Vec<Dim>::Zero();  // sum w (v - d)
  Mat<Dim> B = Mat<Dim>::Zero();       // APIC: sum w v dx^T, or sum v grad w^T for multilinear weights
  Mat<Dim> L = Mat<Dim>::Zero();       // sum v grad w^T (deformation field)
};

// The 2D sums with the tensor product factored by axis: the inner loop over a row of nodes
// accumulates 1D sums, combined with the row's weights once per row.
// With `Mls`, sums.L is the deformation field's sum_i w_ip v_i (x_i - x_p)^T, still to be multiplied by
// D_p^-1; it is left out where that is APIC's B_p of the same sums (the USL gather), whose C_p is L_p.
template <class Kernel, VelocityRule Rule, G2PParts Parts, bool DeformationFromMotion, bool Mls>
[[gnu::always_inline]] inline void accumulate_2d(const Stencil<2, Kernel>& stencil, int base, int row_stride,
                                                 const G2PFields<2>& fields, G2PSums<2>& sums) {
  constexpr int N = Kernel::support;
  constexpr bool motion = Parts.velocity || Parts.position;
  constexpr bool flip = Parts.velocity && Rule == VelocityRule::flip_family;
  constexpr bool affine_from_weights =
      Parts.velocity && Rule == VelocityRule::apic && !Kernel::affine_from_gradient;
  constexpr bool affine_from_gradient =
      Parts.velocity && Rule == VelocityRule::apic && Kernel::affine_from_gradient;
  constexpr bool deformation_from_motion = Parts.deformation && DeformationFromMotion;
  constexpr bool motion_gradient = affine_from_gradient || (deformation_from_motion && !Mls);
  constexpr bool motion_moment = affine_from_weights || (deformation_from_motion && Mls);
  constexpr bool separate_deformation = Parts.deformation && !DeformationFromMotion;
  double w_dist_x[N];
  for (int a = 0; a < N; ++a) w_dist_x[a] = stencil.w[0][a] * stencil.dist[0][a];
  for (int b = 0; b < N; ++b) {
    Vec<2> S = Vec<2>::Zero(), T = Vec<2>::Zero(), U = Vec<2>::Zero(), S_sub = Vec<2>::Zero();
    Vec<2> S_def = Vec<2>::Zero(), T_def = Vec<2>::Zero();
    const int row = base + b * row_stride;
    for (int a = 0; a < N; ++a) {
      const int i = row + a;
      const double wa = stencil.w[0][a], dwa = stencil.dw[0][a];
      if constexpr (motion) {
        const Vec<2>& v = (*fields.motion)[i];
        S += wa * v;
        if constexpr (motion_gradient) T += dwa * v;
        if constexpr (motion_moment) U += w_dist_x[a] * v;
      }
      if constexpr (flip) S_sub += wa * (*fields.subtract)[i];
      if constexpr (separate_deformation) {
        const Vec<2>& v = (*fields.deformation)[i];
        S_def += wa * v;
        if constexpr (Mls)
          T_def += w_dist_x[a] * v;
        else
          T_def += dwa * v;
      }
    }
    const double wb = stencil.w[1][b], dwb = stencil.dw[1][b];
    // The y factor of the deformation sums: dw_b for the gradient, w_b (y_i - y_p) for MLS's moment.
    const double deformation_y = Mls ? wb * stencil.dist[1][b] : dwb;
    if constexpr (motion) sums.v_pic += wb * S;
    if constexpr (flip) sums.v_flip += wb * (S - S_sub);
    if constexpr (affine_from_weights) {
      sums.B.col(0) += wb * U;
      sums.B.col(1) += (wb * stencil.dist[1][b]) * S;
    }
    if constexpr (affine_from_gradient) {
      sums.B.col(0) += wb * T;
      sums.B.col(1) += dwb * S;
    }
    if constexpr (deformation_from_motion && !(Mls && affine_from_weights)) {
      sums.L.col(0) += wb * (Mls ? U : T);
      sums.L.col(1) += deformation_y * S;
    }
    if constexpr (separate_deformation) {
      sums.L.col(0) += wb * T_def;
      sums.L.col(1) += deformation_y * S_def;
    }
  }
}

// With `Mls`, sums.L is the deformation field's sum_i w_ip v_i (x_i - x_p)^T, still to be multiplied by D_p^-1.
template <int Dim, class Kernel, VelocityRule Rule, G2PParts Parts, bool Mls>
[[gnu::always_inline]] inline void accumulate_generic(const Stencil<Dim, Kernel>& stencil, int base,
                                                      const IVec<Dim>& stride, const G2PFields<Dim>& fields,
                                                      G2PSums<Dim>& sums) {
  stencil.for_each_node(stride, [&](int offset, double w, const Vec<Dim>& grad_w, const Vec<Dim>& dx) {
    const int i = base + offset;
    if constexpr (Parts.velocity || Parts.position) {
      const Vec<Dim>& v = (*fields.motion)[i];
      sums.v_pic += w * v;
      if constexpr (Parts.velocity && Rule == VelocityRule::flip_family)
        sums.v_flip += w * (v - (*fields.subtract)[i]);
      if constexpr (Parts.velocity && Rule == VelocityRule::apic) {
        if constexpr (Kernel::affine_from_gradient)
          sums.B += v * grad_w.transpose();
        else
          sums.B += (w * v) * dx.transpose();
      }
    }
    if constexpr (Parts.deformation) {
      if constexpr (Mls)
        sums.L += (w * (*fields.deformation)[i]) * dx.transpose();
      else
        sums.L += (*fields.deformation)[i] * grad_w.transpose();
    }
  });
}

template <int Dim, class Kernel, VelocityRule Rule, DeformationKind Deformation, G2PParts Parts,
          bool DeformationFromMotion, bool Mls>
void g2p_particles(const Kernel& kernel, const G2PFields<Dim>& fields, double dt, const Grid<Dim>& grid,
                   Particles<Dim>& particles) {
  const double inv_h = 1.0 / grid.h;
  for_each_stencil_in_order(
      kernel, particles.position, grid.h, grid.cells, static_cast<std::ptrdiff_t>(particles.size()),
      fields.particle_bounds, [&](std::ptrdiff_t p, const Stencil<Dim, Kernel>& stencil) {
        const int base = grid.index(stencil.base);
        G2PSums<Dim> sums;
        if constexpr (Dim == 2)
          accumulate_2d<Kernel, Rule, Parts, DeformationFromMotion, Mls>(stencil, base, grid.stride[1], fields,
                                                                         sums);
        else
          accumulate_generic<Dim, Kernel, Rule, Parts, Mls>(stencil, base, grid.stride, fields, sums);
        if constexpr (Parts.velocity) {
          if constexpr (Rule == VelocityRule::pic) particles.velocity[p] = sums.v_pic;
          if constexpr (Rule == VelocityRule::flip_family)
            particles.velocity[p] = fields.flip_weight * particles.velocity[p] + sums.v_flip;
          if constexpr (Rule == VelocityRule::apic) {
            particles.velocity[p] = sums.v_pic;
            if constexpr (Kernel::affine_from_gradient) {
              particles.affine[p] = sums.B;
            } else if constexpr (constant_inertia<Kernel>) {
              particles.affine[p] = constant_inverse_inertia<Kernel>(inv_h) * sums.B;
            } else {
              const Vec<Dim> D = stencil.inertia();
              for (int d = 0; d < Dim; ++d) particles.affine[p].col(d) = sums.B.col(d) / D[d];
            }
          }
        }
        if constexpr (Parts.position) particles.position[p] += dt * sums.v_pic;
        if constexpr (Parts.deformation) {
          if constexpr (Mls) {
            if constexpr (DeformationFromMotion && Parts.velocity && Rule == VelocityRule::apic)
              sums.L = particles.affine[p];
            else
              sums.L *= constant_inverse_inertia<Kernel>(inv_h);
          }
          const Mat<Dim>& L = sums.L;
          if constexpr (Deformation == DeformationKind::J) {
            update_deformation<Dim, Deformation>(L, dt, particles.J[p], nullptr);
            if (fields.observed_F) update_F_linear<Dim>(L, dt, (*fields.observed_F)[p]);
          } else {
            update_deformation<Dim, Deformation>(L, dt, particles.J[p], &particles.deformation_gradient[p]);
          }
          if (fields.velocity_gradient) (*fields.velocity_gradient)[p] = L;
        }
      });
}

}  // namespace detail

// With `Force` mls, the deformation takes MLS-MPM's velocity gradient (B-splines only).
template <int Dim, class Kernel, VelocityRule Rule, DeformationKind Deformation, G2PParts Parts,
          ForceKind Force = ForceKind::gradient>
void g2p(const Kernel& kernel, const G2PFields<Dim>& fields, double dt, const Grid<Dim>& grid,
         Particles<Dim>& particles) {
  constexpr bool mls = Force == ForceKind::mls;
  // When the deformation comes from the motion field (USL), one set of sums serves both.
  if constexpr (Parts.deformation && (Parts.velocity || Parts.position)) {
    if (fields.deformation == fields.motion) {
      detail::g2p_particles<Dim, Kernel, Rule, Deformation, Parts, true, mls>(kernel, fields, dt, grid,
                                                                              particles);
      return;
    }
  }
  detail::g2p_particles<Dim, Kernel, Rule, Deformation, Parts, false, mls>(kernel, fields, dt, grid, particles);
}

// Interpolates a nodal field (scalars or vectors) to the particles: q_p = sum_i w_ip s_i.
template <int Dim, class Kernel, class T>
void g2p_interpolate(const Kernel& kernel, const std::vector<T>& nodal, const Grid<Dim>& grid,
                     const Particles<Dim>& particles, std::span<const std::ptrdiff_t> particle_bounds,
                     std::vector<T>& q) {
  for_each_stencil_in_order(
      kernel, particles.position, grid.h, grid.cells, static_cast<std::ptrdiff_t>(particles.size()),
      particle_bounds, [&](std::ptrdiff_t p, const Stencil<Dim, Kernel>& stencil) {
        const int base = grid.index(stencil.base);
        T sum = zero_of<T>();
        stencil.for_each_node(grid.stride, [&](int offset, double w, const Vec<Dim>&, const Vec<Dim>&) {
          sum += w * nodal[base + offset];
        });
        q[p] = sum;
      });
}

}  // namespace ks
