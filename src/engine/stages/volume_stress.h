#pragma once
// The constitutive update: V_p sigma_p = J V0 (-P I + 2 mu dev(sym L) + mu_b tr(L) I) of every particle
// (engine/materials/fluid.h), from the EOS at its J or from the smoothed pressure when nodal pressure
// smoothing gave one; without P for the implicit integrator, whose pressure acts through its solve. Nothing to do when the measures of the state have formed it already
// (Model::volume_stress_current).
#include "engine/simulation/model.h"

namespace ks {

// Team stage: each thread its static share of the particles.
template <int Dim>
void volume_stress(Model<Dim>& model, TeamBarrier&) {
  if (model.volume_stress_current) return;
  const Particles<Dim>& particles = model.particles;
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(particles.size());
  const bool smoothed = !model.smoothed_pressure.empty();
  const double mu = model.material.viscosity, rho0 = model.material.density;
  const double alpha_h = model.solver.bulk_viscosity * model.grid.h;
  const bool has_L = !particles.velocity_gradient.empty();
  std::visit(
      [&](const auto& eos) {
#pragma omp for schedule(static) nowait
        for (std::ptrdiff_t p = 0; p < n; ++p) {
          const double J = particles.J[p];
          const double P = !model.pressure_in_stress ? 0.0 : smoothed ? model.smoothed_pressure[p] : eos.pressure(J);
          const double mu_b =
              alpha_h > 0.0 ? bulk_viscosity_coefficient(alpha_h, rho0, J, eos.tangent_bulk_modulus(J)) : 0.0;
          model.volume_stress[p] =
              fluid_volume_stress<Dim>(P, J, particles.reference_volume[p],
                                       has_L ? &particles.velocity_gradient[p] : nullptr, mu, mu_b);
        }
      },
      model.eos);
}

}  // namespace ks
