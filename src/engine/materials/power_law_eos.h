#pragma once
// Power-law equation of state (Cueto-Felgueroso et al. 2004, eq. 64), as used by the problem statement:
//   P = K (J^-g - 1),   tangent bulk modulus K_t = -J dP/dJ = g K J^-g,
//   stored energy per reference volume W = K [(J^(1-g) - 1)/(g - 1) + J - 1]  (g = 1: K [J - 1 - ln J]),
//   so that P = -dW/dJ.  Scene: materials.NAME.{eos: "power", K [Pa], gamma}.
#include <algorithm>
#include <cmath>

namespace ks {

class PowerLawEos {
 public:
  PowerLawEos(double K, double gamma) : K_(K), gamma_(gamma) {
    // An integer exponent (the usual 7) is raised by repeated squaring: std::pow would dominate the
    // cost of a particle's stress.
    if (gamma == std::floor(gamma) && gamma >= 1.0 && gamma <= 64.0) integer_gamma_ = static_cast<int>(gamma);
  }

  struct Point {
    double pressure, tangent_bulk_modulus, stored_energy;
  };
  // All three at once, sharing J^-g (the per-step state measures need them together).
  Point evaluate(double J) const {
    const double r = power_minus_gamma(J);
    const double W =
        gamma_ == 1.0 ? K_ * (J - 1.0 - std::log(J)) : K_ * ((J * r - 1.0) / (gamma_ - 1.0) + J - 1.0);
    return {K_ * (r - 1.0), gamma_ * K_ * r, W};
  }

  double pressure(double J) const { return K_ * (power_minus_gamma(J) - 1.0); }
  double tangent_bulk_modulus(double J) const { return gamma_ * K_ * power_minus_gamma(J); }
  double stored_energy(double J) const {
    if (gamma_ == 1.0) return K_ * (J - 1.0 - std::log(J));
    return K_ * ((J * power_minus_gamma(J) - 1.0) / (gamma_ - 1.0) + J - 1.0);
  }
  // J of fluid at rest at the current depth d below a flat free surface (the argument is rho0 g d):
  // integrating dP/dd = rho g = rho0 g / J gives J^(1-g) = 1 + (g - 1) rho0 g d / (g K)  (g = 1: exp(-rho0 g
  // d/K)).
  double hydrostatic_J(double rho0_g_depth) const {
    if (gamma_ == 1.0) return std::exp(-rho0_g_depth / K_);
    return std::pow(1.0 + (gamma_ - 1.0) * rho0_g_depth / (gamma_ * K_), 1.0 / (1.0 - gamma_));
  }
  // The inverse of pressure(): J = (P / K + 1)^(-1/g) (g = 1: the same). The law holds no tension beyond
  // -K (J -> infinity): a lower P is taken at -0.999 K.
  double J_of_pressure(double P) const { return std::pow(std::max(P / K_, -0.999) + 1.0, -1.0 / gamma_); }
  double K() const { return K_; }

 private:
  double power_minus_gamma(double J) const {
    if (integer_gamma_ == 0) return std::pow(J, -gamma_);
    double result = 1.0, base = J;
    for (int n = integer_gamma_; n != 0; n >>= 1) {
      if (n & 1) result *= base;
      base *= base;
    }
    return 1.0 / result;
  }

  double K_, gamma_;
  int integer_gamma_ = 0;
};

}  // namespace ks
