#pragma once
// The tensor-product stencil of one particle: the one small interface every transfer uses
// ("find the nodes and their weights", as Uintah's ParticleInterpolator).
#include <omp.h>

#include <algorithm>
#include <cstddef>
#include <span>
#include <type_traits>
#include <variant>
#include <vector>

#include "engine/core/types.h"
#include "engine/executor/parallel_region.h"
#include "engine/executor/shares.h"
#include "engine/kernels/cubic_bspline.h"
#include "engine/kernels/gimp.h"
#include "engine/kernels/linear.h"
#include "engine/kernels/quadratic_bspline.h"

namespace ks {

using AnyKernel = std::variant<LinearKernel, GimpKernel, QuadraticBSplineKernel, CubicBSplineKernel>;

// Nodes per axis that a particle's stencil spans: two particles talk through the grid when they are
// closer than this many cells along every axis.
inline int kernel_support(const AnyKernel& kernel) {
  return std::visit([](const auto& k) { return std::decay_t<decltype(k)>::support; }, kernel);
}

// Whether a kernel's APIC inertia D_p = sum_i w_ip (x_i - x_p)(x_i - x_p)^T is the same for every particle,
// inertia_in_cells h^2 I (the B-splines; Jiang et al. 2015): what MLS-MPM's force needs.
template <class Kernel>
constexpr bool constant_inertia = Kernel::inertia_in_cells > 0.0;

// D_p^-1 of such a kernel, a scalar: 4 / h^2 for the quadratic B-spline, 3 / h^2 for the cubic.
template <class Kernel>
[[gnu::always_inline]] inline double constant_inverse_inertia(double inv_h) {
  static_assert(constant_inertia<Kernel>);
  return inv_h * inv_h / Kernel::inertia_in_cells;
}

template <int Dim, class Kernel>
struct Stencil {
  static constexpr int N = Kernel::support;
  IVec<Dim> base;       // first node along each axis (physical node index, may be a ghost)
  double w[Dim][N];     // 1D weights
  double dw[Dim][N];    // 1D derivatives, per metre
  double dist[Dim][N];  // x_i - x_p, metres

  Stencil() = default;  // filled by assignment before use (StencilsAhead)
  Stencil(const Kernel& kernel, const Vec<Dim>& x, double h, const IVec<Dim>& cells)
      : Stencil(kernel, x, h, 1.0 / h, cells) {}
  // With 1/h given: the transfers hoist the division out of their particle loops.
  [[gnu::always_inline]] Stencil(const Kernel& kernel, const Vec<Dim>& x, double h, double inv_h,
                                 const IVec<Dim>& cells) {
    if constexpr (Dim == 2 && weights_in_pairs) {
      // Both axes at once, lane d the scalar form's axis d.
      const DoublePair xc = DoublePair{x[0], x[1]} * inv_h;
      IntPair first;
      DoublePair wa[N], dwa[N];
      kernel.weights(xc, IntPair{cells[0], cells[1]}, first, wa, dwa);
      for (int d = 0; d < 2; ++d) base[d] = first[d];
      for (int a = 0; a < N; ++a) {
        const DoublePair dw_per_metre = dwa[a] * inv_h, dx = (as_real(first + a) - xc) * h;
        for (int d = 0; d < 2; ++d) {
          w[d][a] = wa[a][d];
          dw[d][a] = dw_per_metre[d];
          dist[d][a] = dx[d];
        }
      }
      return;
    }
    for (int d = 0; d < Dim; ++d) {
      const double xc = x[d] * inv_h;
      kernel.weights(xc, cells[d], base[d], w[d], dw[d]);
      for (int a = 0; a < N; ++a) {
        dw[d][a] *= inv_h;
        dist[d][a] = (base[d] + a - xc) * h;
      }
    }
  }

  // Whether the kernel's weights take both axes of a 2D stencil at once (branch-free formulas).
  static constexpr bool weights_in_pairs = requires(const Kernel& k, DoublePair x, IntPair i, DoublePair* v) {
    k.weights(x, i, i, v, v);
  };

  // Calls f(offset, weight, weight gradient, x_i - x_p) for every node of the stencil; `offset` is the
  // node's index in a grid whose strides are `stride`, relative to the base node.
  template <class F>
  void for_each_node(const IVec<Dim>& stride, F&& f) const {
    if constexpr (Dim == 2) {
      for (int a = 0; a < N; ++a)
        for (int b = 0; b < N; ++b) {
          const Vec<2> grad(dw[0][a] * w[1][b], w[0][a] * dw[1][b]);
          const Vec<2> dx(dist[0][a], dist[1][b]);
          f(a * stride[0] + b * stride[1], w[0][a] * w[1][b], grad, dx);
        }
    } else {
      for (int a = 0; a < N; ++a)
        for (int b = 0; b < N; ++b)
          for (int c = 0; c < N; ++c) {
            const Vec<3> grad(dw[0][a] * w[1][b] * w[2][c], w[0][a] * dw[1][b] * w[2][c],
                              w[0][a] * w[1][b] * dw[2][c]);
            const Vec<3> dx(dist[0][a], dist[1][b], dist[2][c]);
            f(a * stride[0] + b * stride[1] + c * stride[2], w[0][a] * w[1][b] * w[2][c], grad, dx);
          }
    }
  }

  // APIC inertia along each axis, D_p = sum_i w_i (x_i - x_p)^2 (diagonal for tensor-product kernels).
  Vec<Dim> inertia() const {
    Vec<Dim> D;
    for (int d = 0; d < Dim; ++d) {
      D[d] = 0.0;
      for (int a = 0; a < N; ++a) D[d] += w[d][a] * dist[d][a] * dist[d][a];
    }
    return D;
  }
};

// The stencils of a run of particles particle(k), k = begin, begin + 1, ... < end, formed a batch ahead of
// their use: each is a chain of dependent operations (floor, cell offset, weights) that the CPU then
// overlaps with the node loops of the particles before it, which takes about a tenth off a 2D step.
template <int Dim, class Kernel, class ParticleOf>
class StencilsAhead {
 public:
  StencilsAhead(const Kernel& kernel, const std::vector<Vec<Dim>>& position, double h, double inv_h,
                const IVec<Dim>& cells, ParticleOf particle, std::ptrdiff_t begin, std::ptrdiff_t end)
      : kernel_(kernel),
        position_(position),
        h_(h),
        inv_h_(inv_h),
        cells_(cells),
        particle_(particle),
        first_(begin),
        next_batch_(begin),
        end_(end) {}

  // The stencil of particle(k); k goes up one by one from begin.
  [[gnu::always_inline]] decltype(auto) operator[](std::ptrdiff_t k) {
    if constexpr (batch == 1) {
      return Stencil<Dim, Kernel>(kernel_, position_[particle_(k)], h_, inv_h_, cells_);
    } else {
      if (k == next_batch_) {
        first_ = k;
        next_batch_ = std::min(k + batch, end_);
        for (std::ptrdiff_t j = k; j < next_batch_; ++j)
          stencils_[j - k] = Stencil<Dim, Kernel>(kernel_, position_[particle_(j)], h_, inv_h_, cells_);
      }
      return (stencils_[k - first_]);
    }
  }

 private:
  // GIMP's weights branch on where the particle sits in its cell, and formed ahead its stencils make the
  // step slower (bench/README.md): they are formed in place, one at a time.
  static constexpr std::ptrdiff_t batch = std::is_same_v<Kernel, GimpKernel> ? 1 : 8;
  const Kernel& kernel_;
  const std::vector<Vec<Dim>>& position_;
  const double h_, inv_h_;
  const IVec<Dim> cells_;
  ParticleOf particle_;
  std::ptrdiff_t first_, next_batch_, end_;
  Stencil<Dim, Kernel> stencils_[batch];
};

// Calls f(p, stencil of particle p) for every particle p < count, in parallel: the shares `bounds` gives
// (engine/executor/shares.h; equal ones when empty), what a thread leaves taken by whoever is free, the
// stencils of each run formed ahead. For updates that are each particle's own (gathers from the grid, moves),
// so any split gives the same result; f may move particle p itself, whose stencil is formed before f sees it.
template <int Dim, class Kernel, class F>
void for_each_stencil_in_order(const Kernel& kernel, const std::vector<Vec<Dim>>& position, double h,
                               const IVec<Dim>& cells, std::ptrdiff_t count,
                               std::span<const std::ptrdiff_t> bounds, F&& f) {
  constexpr std::ptrdiff_t run = 128;  // particles a claim takes: a few microseconds of a G2P
  const double inv_h = 1.0 / h;
  Shares shares = Shares::of(count, bounds);
  parallel_region([&] {
    shares.run(run, [&](std::ptrdiff_t begin, std::ptrdiff_t end) {
      const auto particle_of = [](std::ptrdiff_t k) { return k; };
      StencilsAhead<Dim, Kernel, decltype(particle_of)> stencils(kernel, position, h, inv_h, cells,
                                                                 particle_of, begin, end);
      for (std::ptrdiff_t p = begin; p < end; ++p) f(p, stencils[p]);
    });
  });
}

}  // namespace ks
