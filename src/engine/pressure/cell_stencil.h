#pragma once
// The quadratic B-spline stencil of a particle on the cell centres (engine/pressure/mac_grid.h): the 3^d
// cells whose centres lie within 1.5 h, with their weights. The implicit integrator weighs the particles
// to the cells and interpolates the solved pressure back with it, whatever the transfers' kernel, so that
// its fields are smooth (C1) and reproduce linear ones.
#include <algorithm>

#include "engine/kernels/quadratic_bspline.h"
#include "engine/pressure/mac_grid.h"

namespace ks {

template <int Dim>
struct CellStencil {
  IVec<Dim> base;  // the first cell along each axis (a ghost at most one beyond a wall)
  double w[Dim][3];

  CellStencil(const Vec<Dim>& x, const MacGrid<Dim>& grid) {
    double dw[3];
    for (int d = 0; d < Dim; ++d) {
      // Cell-centre coordinates, kept inside the domain so that the stencil stays within the ghost layer.
      const double xc = std::clamp(x[d] / grid.h() - 0.5, -0.5, grid.cells()[d] - 0.5 - 1e-9);
      QuadraticBSplineKernel{}.weights(xc, grid.cells()[d], base[d], w[d], dw);
    }
  }

  // f(cell, weight) for the 3^d cells.
  template <class F>
  void for_each_cell(F&& f) const {
    constexpr int count = Dim == 2 ? 9 : 27;
    for (int k = 0; k < count; ++k) {
      IVec<Dim> c;
      double weight = 1.0;
      for (int d = 0, rest = k; d < Dim; ++d, rest /= 3) {
        c[d] = base[d] + rest % 3;
        weight *= w[d][rest % 3];
      }
      f(static_cast<const IVec<Dim>&>(c), weight);
    }
  }
};

}  // namespace ks
