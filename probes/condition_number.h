#pragma once
// cond(F) = sigma_max / sigma_min, the 2-norm condition number of the deformation gradient: 1 for a
// rigid motion, large when the material has been stretched in one direction and squeezed in another.
#include <Eigen/SVD>
#include <cmath>
#include <limits>

#include "engine/core/types.h"

namespace ks {

// Singular values of a 2x2 matrix in closed form: with E = (a + d)/2, F = (a - d)/2, G = (c + b)/2,
// H = (c - b)/2, sigma = sqrt(E^2 + H^2) +- sqrt(F^2 + G^2).
inline double condition_number(const Mat<2>& m) {
  const double E = 0.5 * (m(0, 0) + m(1, 1)), F = 0.5 * (m(0, 0) - m(1, 1));
  const double G = 0.5 * (m(1, 0) + m(0, 1)), H = 0.5 * (m(1, 0) - m(0, 1));
  const double Q = std::sqrt(E * E + H * H), R = std::sqrt(F * F + G * G);
  const double smallest = std::abs(Q - R);
  return smallest > 0.0 ? (Q + R) / smallest : std::numeric_limits<double>::infinity();
}

inline double condition_number(const Mat<3>& m) {
  const Eigen::JacobiSVD<Mat<3>> svd(m);
  const Vec<3> sigma = svd.singularValues();
  return sigma[2] > 0.0 ? sigma[0] / sigma[2] : std::numeric_limits<double>::infinity();
}

}  // namespace ks
