#pragma once
// The particles of a scene's bodies: each box filled at spacing h / ppc along every axis, starting half a
// spacing in (for ppc 2, the cell quarter points), at rest, with mass rho0 V0. A body started
// "hydrostatic" takes J from the weight of the column above each particle (its free surface at the box's
// top) and the current volume spacing^d, so that rho = rho0 / J; a "stress_free" one has J = 1.
// `with_pressure` also gives each particle its pressure (the implicit integrator's state): P(J), or for
// an incompressible fluid the column weight rho0 g depth of a hydrostatic body.
#include <cmath>
#include <cstdint>
#include <variant>

#include "engine/materials/fluid.h"
#include "engine/scene/scene.h"
#include "engine/scene/scene_limits.h"
#include "engine/state/particles.h"

namespace ks {

template <int Dim>
Particles<Dim> seed_particles(const Scene& scene, const MaterialSpec& material, const AnyEos& eos,
                              bool with_pressure) {
  const auto to_vec = [](const std::vector<double>& values) {
    Vec<Dim> v;
    for (int d = 0; d < Dim; ++d) v[d] = values[d];
    return v;
  };
  Particles<Dim> particles;
  const double h = scene.cell_size, g = to_vec(scene.gravity).norm();
  for (const BodySpec& body : scene.bodies) {
    const double spacing = h / body.particles_per_cell;
    const Vec<Dim> lo = to_vec(body.min), hi = to_vec(body.max);
    const std::vector<double> lattice = lattice_counts(scene, body);  // within kMaxParticles in all
    IVec<Dim> count;
    for (int d = 0; d < Dim; ++d) count[d] = static_cast<int>(lattice[d]);
    const int total = count.prod();
    for (int k = 0; k < total; ++k) {
      Vec<Dim> x;
      int rest = k;
      for (int d = 0; d < Dim; ++d) {
        x[d] = lo[d] + (rest % count[d] + 0.5) * spacing;
        rest /= count[d];
      }
      double J = 1.0, pressure = 0.0;
      if (body.initial_state == InitialState::hydrostatic) {
        const double column_weight = material.density * g * (hi[Dim - 1] - x[Dim - 1]);
        J = std::visit([&](const auto& law) { return law.hydrostatic_J(column_weight); }, eos);
        pressure = material.incompressible()
                       ? column_weight
                       : std::visit([&](const auto& law) { return law.pressure(J); }, eos);
      }
      if (with_pressure) particles.pressure.push_back(pressure);
      const double volume0 = std::pow(spacing, Dim) / J;
      particles.position.push_back(x);
      particles.velocity.push_back(Vec<Dim>::Zero());
      particles.mass.push_back(material.density * volume0);
      particles.reference_volume.push_back(volume0);
      particles.J.push_back(J);
      particles.id.push_back(static_cast<std::uint32_t>(particles.id.size()));
    }
  }
  return particles;
}

}  // namespace ks
