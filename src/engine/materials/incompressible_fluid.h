#pragma once
// The incompressible limit of the fluid (materials.NAME.K "incompressible"): no pressure from J, which stays
// 1; the pressure is the implicit integrator's, the Lagrange multiplier of div v = 0
// (engine/schemes/implicit_pressure.h). Infinite tangent modulus and sound speed; no stored energy.
#include <limits>

namespace ks {

class IncompressibleFluid {
 public:
  struct Point {
    double pressure, tangent_bulk_modulus, stored_energy;
  };
  Point evaluate(double) const { return {0.0, std::numeric_limits<double>::infinity(), 0.0}; }
  double pressure(double) const { return 0.0; }
  double tangent_bulk_modulus(double) const { return std::numeric_limits<double>::infinity(); }
  double stored_energy(double) const { return 0.0; }
  double hydrostatic_J(double) const { return 1.0; }
  double J_of_pressure(double) const { return 1.0; }
  double K() const { return std::numeric_limits<double>::infinity(); }
};

}  // namespace ks
