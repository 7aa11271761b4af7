#pragma once
// The deformation update of one particle from its velocity gradient L = sum_i v_i (grad w_ip)^T over a
// step dt (docs/physics.md, "Deformation"):
//   J       J <- J (1 + dt tr L)   (the linear form, so that J <= 0 shows up rather than hiding)
//   F       F <- (I + dt L) F, J = det F
//   F_exp2  F <- (I + A + A^2/2) F with A = dt L, J = det F: each eigen-factor 1 + l + l^2/2 >= 1/2, so J
//           stays positive (the truncated exponential of the independent investigation of the case)
#include <cmath>

#include "engine/core/types.h"
#include "engine/scene/scene.h"

namespace ks {

// F = J^(1/d) I: the isotropic deformation of volume ratio J, a fluid's F where only J is known.
template <int Dim>
Mat<Dim> isotropic_deformation_gradient(double J) {
  return std::pow(J, 1.0 / Dim) * Mat<Dim>::Identity();
}

// F <- (I + dt L) F: the observed F of a scheme that tracks J alone (probes), and the F rule.
template <int Dim>
[[gnu::always_inline]] inline void update_F_linear(const Mat<Dim>& L, double dt, Mat<Dim>& F) {
  F = (Mat<Dim>::Identity() + dt * L) * F;
}

// `F` is the particle's deformation gradient for the F rules, unused for J.
template <int Dim, DeformationKind Kind>
[[gnu::always_inline]] inline void update_deformation(const Mat<Dim>& L, double dt, double& J, Mat<Dim>* F) {
  if constexpr (Kind == DeformationKind::J) {
    J *= 1.0 + dt * L.trace();
  } else {
    const Mat<Dim> A = dt * L;
    if constexpr (Kind == DeformationKind::F)
      *F = (Mat<Dim>::Identity() + A) * *F;
    else
      *F = (Mat<Dim>::Identity() + A + 0.5 * A * A) * *F;
    J = F->determinant();
  }
}

}  // namespace ks
