#pragma once
// Tait equation of state as given by the problem statement:
//   P = C K (exp((1 - J)/C) - 1),   K_t = -J dP/dJ = K J exp((1 - J)/C),
//   W = C K [C (exp((1 - J)/C) - 1) + J - 1]  (P = -dW/dJ),  C = 0.0894 the universal Tait constant.
//   Scene: materials.NAME.{eos: "tait", K [Pa], C}.
#include <algorithm>
#include <cmath>

namespace ks {

class TaitEos {
 public:
  TaitEos(double K, double C) : K_(K), C_(C) {}

  struct Point {
    double pressure, tangent_bulk_modulus, stored_energy;
  };
  // All three at once, sharing exp((1 - J)/C).
  Point evaluate(double J) const {
    const double e = std::exp((1.0 - J) / C_);
    return {C_ * K_ * (e - 1.0), K_ * J * e, C_ * K_ * (C_ * (e - 1.0) + J - 1.0)};
  }

  double pressure(double J) const { return C_ * K_ * (std::exp((1.0 - J) / C_) - 1.0); }
  double tangent_bulk_modulus(double J) const { return K_ * J * std::exp((1.0 - J) / C_); }
  double stored_energy(double J) const { return C_ * K_ * (C_ * (std::exp((1.0 - J) / C_) - 1.0) + J - 1.0); }
  // J at rest at the current depth d below a flat free surface (the argument is rho0 g d): integrating
  // dP/dd = rho0 g / J gives C exp((1-J)/C) (J + C) - C (1 + C) = rho0 g d / K, solved by Newton from J = 1.
  double hydrostatic_J(double rho0_g_depth) const {
    const double target = rho0_g_depth / K_;
    double J = 1.0;
    for (int iteration = 0; iteration < 50; ++iteration) {
      const double e = std::exp((1.0 - J) / C_);
      const double residual = C_ * e * (J + C_) - C_ * (1.0 + C_) - target;
      const double slope = -J * e;  // d/dJ of the left side
      const double step = residual / slope;
      J -= step;
      if (std::abs(step) < 1e-15) break;
    }
    return J;
  }
  // The inverse of pressure(): J = 1 - C ln(1 + P / (C K)). The law holds no tension beyond -C K: a lower P
  // is taken at -0.999 C K.
  double J_of_pressure(double P) const { return 1.0 - C_ * std::log1p(std::max(P / (C_ * K_), -0.999)); }
  double K() const { return K_; }

 private:
  double K_, C_;
};

}  // namespace ks
