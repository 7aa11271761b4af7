#pragma once
// A barotropic fluid: sigma = -P(J) I + s(grad v), the EOS chosen once per run (a variant, never a
// per-particle branch). Scene: materials.NAME.{density, eos, K, gamma, C, viscosity}.
#include <cstddef>
#include <variant>
#include <vector>

#include "engine/executor/parallel_region.h"
#include "engine/materials/bulk_viscosity.h"
#include "engine/materials/incompressible_fluid.h"
#include "engine/materials/newtonian_viscosity.h"
#include "engine/materials/power_law_eos.h"
#include "engine/materials/tait_eos.h"
#include "engine/scene/scene.h"

namespace ks {

using AnyEos = std::variant<PowerLawEos, TaitEos, IncompressibleFluid>;

inline AnyEos make_eos(const MaterialSpec& spec) {
  if (spec.incompressible()) return IncompressibleFluid{};
  if (spec.eos == EosKind::tait) return TaitEos(spec.K, spec.C);
  return PowerLawEos(spec.K, spec.gamma);
}

// P(J_p) of every particle's J_p by `eos`, in parallel, into `pressures` (resized to match).
inline void eos_pressures(const AnyEos& eos, const std::vector<double>& J, std::vector<double>& pressures) {
  pressures.resize(J.size());
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(J.size());
  std::visit(
      [&](const auto& law) {
        parallel_region([&] {
#pragma omp for schedule(static)
          for (std::ptrdiff_t p = 0; p < n; ++p) pressures[p] = law.pressure(J[p]);
        });
      },
      eos);
}

// V_p sigma_p = J V0 (-P I + 2 mu dev(sym L) + mu_b tr(L) I): the pressure, the Newtonian viscous stress
// and the artificial bulk viscosity (materials/bulk_viscosity.h); a zero mu or mu_b leaves its term out.
// Inlined into the per-particle passes.
template <int Dim>
[[gnu::always_inline]] inline Mat<Dim> fluid_volume_stress(double pressure, double J, double V0, const Mat<Dim>* velocity_gradient,
                             double mu, double mu_b) {
  Mat<Dim> sigma = -pressure * Mat<Dim>::Identity();
  if (mu > 0.0) sigma += viscous_stress(*velocity_gradient, mu);
  if (mu_b > 0.0) sigma += bulk_viscous_stress(*velocity_gradient, mu_b);
  return (J * V0) * sigma;
}

}  // namespace ks
