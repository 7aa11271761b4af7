#pragma once
// Artificial bulk viscosity, the linear term of von Neumann-Richtmyer / Landshoff (LS-DYNA's Q1):
//   sigma += mu_b tr(D) I,   mu_b = alpha rho c_t h,   c_t = sqrt(K_t / rho) the tangent wave speed.
// It acts on the dilatation rate only, so an incompressible flow (the slosh, the surge) does not feel it;
// an acoustic mode of wavenumber k is damped at the rate alpha c_t h k^2 / 2 against its frequency c_t k,
// a damping ratio of about alpha k h / 2: order alpha at the cell scale, alpha h / H for the column's own
// mode. Applied in expansion as well as compression (unlike a shock viscosity), so the dissipation
// mu_b tr(D)^2 is never negative and the cell-scale ringing is damped on both half-cycles.
// mu_b / rho = alpha c_t h is a diffusivity: explicit stability needs dt <= h / (2 d alpha c_t).
// Scene: solver.bulk_viscosity (alpha, 0 = off).
#include <cmath>

#include "engine/core/types.h"

namespace ks {

// mu_b for a particle of current density rho0 / J and tangent bulk modulus K_t; alpha_h = alpha h.
inline double bulk_viscosity_coefficient(double alpha_h, double rho0, double J, double tangent_bulk_modulus) {
  return alpha_h * std::sqrt(tangent_bulk_modulus * rho0 / J);
}

// mu_b tr(D) I; tr(D) = tr(L), and in plane strain D_zz = 0, so the in-plane trace is the whole of it.
template <int Dim>
Mat<Dim> bulk_viscous_stress(const Mat<Dim>& velocity_gradient, double coefficient) {
  return (coefficient * velocity_gradient.trace()) * Mat<Dim>::Identity();
}

// sigma_b : D = mu_b tr(D)^2 >= 0.
template <int Dim>
double bulk_viscous_dissipation_rate(const Mat<Dim>& velocity_gradient, double coefficient) {
  const double dilatation = velocity_gradient.trace();
  return coefficient * dilatation * dilatation;
}

}  // namespace ks
