#pragma once
// Newtonian viscosity. D = sym(grad v); deviatoric stress s = 2 mu (D - tr(D)/3 I).
// In 2D this is plane strain (D_zz = 0): the in-plane part is returned, and s_zz = -2 mu tr(D)/3 does not
// enter the in-plane momentum balance. Dissipation per current volume: s : D = 2 mu (D:D - tr(D)^2/3),
// which in 2D includes the out-of-plane term (tr(D)/3)^2 of |dev D|^2.
#include "engine/core/types.h"

namespace ks {

// Inlined into the per-particle passes (the measures pass is large enough that the compiler keeps calls).
template <int Dim>
[[gnu::always_inline]] inline Mat<Dim> viscous_stress(const Mat<Dim>& velocity_gradient, double viscosity) {
  const Mat<Dim> D = 0.5 * (velocity_gradient + velocity_gradient.transpose());
  return 2.0 * viscosity * (D - (D.trace() / 3.0) * Mat<Dim>::Identity());
}

template <int Dim>
double viscous_out_of_plane_stress(const Mat<Dim>& velocity_gradient, double viscosity) {
  return -2.0 * viscosity * velocity_gradient.trace() / 3.0;
}

template <int Dim>
[[gnu::always_inline]] inline double viscous_dissipation_rate(const Mat<Dim>& velocity_gradient, double viscosity) {
  const Mat<Dim> D = 0.5 * (velocity_gradient + velocity_gradient.transpose());
  const double trace = D.trace();
  return 2.0 * viscosity * (D.squaredNorm() - trace * trace / 3.0);
}

}  // namespace ks
