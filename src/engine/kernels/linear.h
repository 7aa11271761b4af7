#pragma once
// Multilinear (tent) shape functions: N(r) = 1 - r for r < 1 (r = |x - x_i| / h).
// Walls: the function itself is unmodified; particles stay inside the box, so the stencil never leaves
// the physical nodes, and the wall nodes get the mirror-image treatment of boundary/symmetry_planes.h.
#include <cmath>

#include "engine/core/fast_floor.h"

namespace ks {

struct LinearKernel {
  static constexpr const char* name = "linear";
  static constexpr int support = 2;  // nodes per axis
  // APIC: for multilinear weights w_i D_p^-1 (x_i - x_p) = grad w_i (Jiang et al. 2015), so the affine
  // matrix is taken from the weight gradients and D_p (singular on a grid line) is never formed.
  static constexpr bool affine_from_gradient = true;
  static constexpr double inertia_in_cells = 0.0;  // not used: the affine matrix comes from gradients

  // x: particle coordinate in cell units from the grid origin; cells: cells along this axis.
  // Fills the first node `base` and, for the `support` nodes from it, weights w and dw/dx (per cell).
  [[gnu::always_inline]] void weights(double x, int cells, int& base, double* w, double* dw) const {
    base = fast_floor(x);
    if (base >= cells) base = cells - 1;  // a particle exactly on the upper wall
    const double f = x - base;
    w[0] = 1.0 - f;
    w[1] = f;
    dw[0] = -1.0;
    dw[1] = 1.0;
  }
};

}  // namespace ks
