#pragma once
// Uniform GIMP (uGIMP) shape functions: the tent function convolved with a particle box of fixed
// half-width l (in cells; l = 1/(2 ppc)), Bardenhagen & Kober 2004, eq. 40, with xi = x_p - x_i, h = 1:
//   S = 1 - (xi^2 + l^2) / (2 l)     |xi| < l
//   S = 1 - |xi|                     l <= |xi| < 1 - l
//   S = (1 + l - |xi|)^2 / (4 l)     1 - l <= |xi| < 1 + l
// Walls: unmodified; near a wall the support reaches one ghost node, which mirrors its interior twin
// (boundary/symmetry_planes.h), so a wall is a plane of symmetry for the particle boxes too.
#include <cmath>

#include "engine/core/fast_floor.h"

namespace ks {

struct GimpKernel {
  static constexpr const char* name = "gimp";
  static constexpr int support = 3;
  static constexpr bool affine_from_gradient = false;
  static constexpr double inertia_in_cells = 0.0;  // D_p varies with the position: computed per particle
  double half_width = 0.25;                        // l, cells

  [[gnu::always_inline]] void weights(double x, int /*cells*/, int& base, double* w, double* dw) const {
    base = fast_floor(x + 0.5) - 1;  // nearest node minus one: 3 nodes cover 1 + l
    const double l = half_width;
    for (int a = 0; a < support; ++a) {
      const double xi = x - (base + a);
      const double r = std::abs(xi);
      const double sign = xi < 0.0 ? -1.0 : 1.0;
      if (r < l) {
        w[a] = 1.0 - (xi * xi + l * l) / (2.0 * l);
        dw[a] = -xi / l;
      } else if (r < 1.0 - l) {
        w[a] = 1.0 - r;
        dw[a] = -sign;
      } else if (r < 1.0 + l) {
        const double s = 1.0 + l - r;
        w[a] = s * s / (4.0 * l);
        dw[a] = -sign * s / (2.0 * l);
      } else {
        w[a] = 0.0;
        dw[a] = 0.0;
      }
    }
  }
};

}  // namespace ks
