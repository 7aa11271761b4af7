#pragma once
// The implicit integrator's cell fields: each particle's volume J V0, mass and pressure weighted to the
// cell centres (engine/pressure/cell_stencil.h), the walls' images folded back in, then per cell the fill
// fraction phi = sum w V / h^d (1 inside the fluid, 0 in air, 1/2 at a flat free surface), the density
// sum w m / sum w V, the start-of-step pressure sum w m p / sum w m and the EOS's tangent modulus at the
// cell's J = rho0 / density. Serial, in particle order: the same sums for any thread count.
#include <algorithm>
#include <cmath>

#include "engine/pressure/cell_stencil.h"
#include "engine/simulation/model.h"

namespace ks {

template <int Dim>
void cell_fields(Model<Dim>& model) {
  PressureFields<Dim>& f = *model.pressure_fields;
  const MacGrid<Dim>& grid = f.grid;
  for (auto* field : {&f.volume, &f.mass, &f.mass_pressure}) std::fill(field->begin(), field->end(), 0.0);
  const Particles<Dim>& particles = model.particles;
  for (std::size_t p = 0; p < particles.size(); ++p) {
    const double V = particles.J[p] * particles.reference_volume[p], m = particles.mass[p];
    const double mp = m * particles.pressure[p];
    CellStencil<Dim>(particles.position[p], grid).for_each_cell([&](const IVec<Dim>& c, double w) {
      const int i = grid.cell(grid.twin(c));  // a ghost's share is its interior twin's image
      f.volume[i] += w * V;
      f.mass[i] += w * m;
      f.mass_pressure[i] += w * mp;
    });
  }
  const double cell_volume = std::pow(grid.h(), Dim), rho0 = model.material.density;
  grid.for_each_interior_cell([&](const IVec<Dim>& c) {
    const int i = grid.cell(c);
    f.fill[i] = f.volume[i] / cell_volume;
    f.density[i] = f.volume[i] > 0.0 ? f.mass[i] / std::min(f.volume[i], cell_volume) : rho0;
    f.previous_pressure[i] = f.mass[i] > 0.0 ? f.mass_pressure[i] / f.mass[i] : 0.0;
    const double J = rho0 / f.density[i];
    f.tangent_modulus[i] = std::visit([&](const auto& eos) { return eos.tangent_bulk_modulus(J); }, model.eos);
  });
}

}  // namespace ks
