#pragma once
// The implicit integrator's cell fields: each particle's volume J V0 and mass weighted to the cell centres
// (engine/pressure/cell_stencil.h), the walls' images folded back in, then per cell the fill fraction
// phi = sum w V / h^d (1 inside the fluid, 0 in air, 1/2 at a flat free surface), the density
// sum w m / sum w V and the EOS's tangent modulus at the cell's J = rho0 / density. The start-of-step
// pressure is the particles' pressure field at the cell centre: the weighted least-squares linear fit of
// their pressures (without images), exact for a linear field, hydrostatic pressure included, where the
// stencil is one-sided (the free surface, the walls); a weighted mean would be biased there by the
// gradient times the offset of the particles' centroid. Serial, in particle order: the same sums for any
// thread count.
#include <algorithm>
#include <cmath>

#include "engine/pressure/cell_stencil.h"
#include "engine/simulation/model.h"

namespace ks {

namespace detail {

// A ridge on the offsets' covariance, in cells^2, below any spread a cell's particles have (a full cell's
// is about 1/4): it only keeps the system regular where they lie on a plane (a sheet one particle thick),
// where the data give no gradient across it.
constexpr double pressure_fit_ridge = 1e-6;

// a of the weighted fit p ~ a + b . dx of the moments, the pressure at the cell centre: the weighted mean
// moved from the particles' centroid to the centre along the fitted gradient, then held within the
// particles' own pressures (a limiter, as for reconstructed slopes: the fit makes no new extreme of a
// noisy field; a linear field's centre value is inside that range at a surface or a wall).
template <int Dim>
double pressure_at_centre(const PressureMoments<Dim>& m) {
  if (m.mass <= 0.0) return 0.0;
  const Vec<Dim> centroid = m.offset / m.mass;
  const double mean = m.pressure / m.mass;
  const Mat<Dim> covariance =
      m.offset_offset / m.mass - centroid * centroid.transpose() + pressure_fit_ridge * Mat<Dim>::Identity();
  const Vec<Dim> gradient = covariance.inverse() * (m.pressure_offset / m.mass - mean * centroid);
  return std::clamp(mean - gradient.dot(centroid), m.lowest, m.highest);
}

}  // namespace detail

template <int Dim>
void cell_fields(Model<Dim>& model) {
  PressureFields<Dim>& f = *model.pressure_fields;
  const MacGrid<Dim>& grid = f.grid;
  for (auto* field : {&f.volume, &f.mass}) std::fill(field->begin(), field->end(), 0.0);
  std::fill(f.moments.begin(), f.moments.end(), PressureMoments<Dim>{});
  const Particles<Dim>& particles = model.particles;
  const double inverse_h = 1.0 / grid.h();
  for (std::size_t p = 0; p < particles.size(); ++p) {
    const double V = particles.J[p] * particles.reference_volume[p], m = particles.mass[p];
    const double pressure = particles.pressure[p];
    const Vec<Dim>& x = particles.position[p];
    CellStencil<Dim>(x, grid).for_each_cell([&](const IVec<Dim>& c, double w) {
      const int i = grid.cell(grid.twin(c));  // a ghost's share is its interior twin's image
      f.volume[i] += w * V;
      f.mass[i] += w * m;
      PressureMoments<Dim>& moments = f.moments[grid.cell(c)];
      const Vec<Dim> dx = (x - grid.cell_centre(c)) * inverse_h;
      const double wm = w * m;
      moments.mass += wm;
      moments.pressure += wm * pressure;
      moments.offset += wm * dx;
      moments.pressure_offset += (wm * pressure) * dx;
      moments.offset_offset += wm * dx * dx.transpose();
      moments.lowest = std::min(moments.lowest, pressure);
      moments.highest = std::max(moments.highest, pressure);
    });
  }
  const double cell_volume = std::pow(grid.h(), Dim), rho0 = model.material.density;
  grid.for_each_interior_cell([&](const IVec<Dim>& c) {
    const int i = grid.cell(c);
    f.fill[i] = f.volume[i] / cell_volume;
    f.density[i] = f.volume[i] > 0.0 ? f.mass[i] / std::min(f.volume[i], cell_volume) : rho0;
    f.previous_pressure[i] = detail::pressure_at_centre(f.moments[i]);
    const double J = rho0 / f.density[i];
    f.tangent_modulus[i] = std::visit([&](const auto& eos) { return eos.tangent_bulk_modulus(J); }, model.eos);
  });
}

}  // namespace ks
