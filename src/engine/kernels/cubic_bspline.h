#pragma once
// Cubic B-spline: N(r) = r^3/2 - r^2 + 2/3 (r < 1), (2 - r)^3 / 6 (1 <= r < 2), r in cells.
// APIC inertia D_p = h^2/3 I (Jiang et al. 2015).
// Walls: unmodified; the stencil reaches up to two ghost nodes beyond a wall, which carry the mirror
// images of their interior twins (boundary/symmetry_planes.h).
#include <cmath>

#include "engine/core/fast_floor.h"

namespace ks {

struct CubicBSplineKernel {
  static constexpr const char* name = "bspline3";
  static constexpr int support = 4;
  static constexpr bool affine_from_gradient = false;
  static constexpr double inertia_in_cells = 1.0 / 3.0;  // D_p / h^2, the same for every particle

  // For one axis (Real double, Index int) or two at once (DoublePair, IntPair: engine/core/fast_floor.h).
  template <class Real, class Index>
  [[gnu::always_inline]] void weights(Real x, Index /*cells*/, Index& base, Real* w, Real* dw) const {
    base = fast_floor(x) - 1;
    const Real f = x - as_real(base);     // in [1, 2): distances to the nodes are f, f-1, 2-f, 3-f
    const Real u = f - 1.0, s = 2.0 - f;  // u, s in [0, 1]
    w[0] = s * s * s / 6.0;
    w[1] = 0.5 * u * u * u - u * u + 2.0 / 3.0;
    w[2] = 0.5 * s * s * s - s * s + 2.0 / 3.0;
    w[3] = u * u * u / 6.0;
    dw[0] = -0.5 * s * s;
    dw[1] = 1.5 * u * u - 2.0 * u;
    dw[2] = -(1.5 * s * s - 2.0 * s);
    dw[3] = 0.5 * u * u;
  }
};

}  // namespace ks
