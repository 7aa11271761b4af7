#pragma once
// Quadratic B-spline: N(r) = 3/4 - r^2 (r < 1/2), (3/2 - r)^2 / 2 (1/2 <= r < 3/2), r in cells.
// APIC inertia D_p = h^2/4 I (Jiang et al. 2015).
// Walls: unmodified (not the boundary-modified splines of Steffen et al.); the stencil reaches one ghost
// node beyond a wall, which carries the mirror image of its interior twin (boundary/symmetry_planes.h).
#include <cmath>

#include "engine/core/fast_floor.h"

namespace ks {

struct QuadraticBSplineKernel {
  static constexpr const char* name = "bspline2";
  static constexpr int support = 3;
  static constexpr bool affine_from_gradient = false;
  static constexpr double inertia_in_cells = 0.25;  // D_p / h^2, the same for every particle

  // For one axis (Real double, Index int) or two at once (DoublePair, IntPair: engine/core/fast_floor.h).
  template <class Real, class Index>
  [[gnu::always_inline]] void weights(Real x, Index /*cells*/, Index& base, Real* w, Real* dw) const {
    base = fast_floor(x - 0.5);
    const Real f = x - as_real(base);  // in [0.5, 1.5)
    const Real a = 1.5 - f, b = f - 1.0, c = f - 0.5;
    w[0] = 0.5 * a * a;
    w[1] = 0.75 - b * b;
    w[2] = 0.5 * c * c;
    dw[0] = -a;
    dw[1] = -2.0 * b;
    dw[2] = c;
  }
};

}  // namespace ks
