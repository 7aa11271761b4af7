#pragma once
// The particles' pressure and J from the implicit integrator's solve, consistent with the EOS: each
// particle takes the solved pressure interpolated to its start-of-step position (the quadratic B-spline
// from the cell centres, engine/pressure/cell_stencil.h, which reproduces the hydrostatic line up to the
// free surface and the walls), then, after the G2P has moved it, the J the EOS gives that pressure,
// J = P^-1(p) (1 for an incompressible fluid), F scaled by (J_new / J)^(1/d) where the scheme tracks it.
// J is thus not integrated from the grid's divergence: the solve has made the volume change and the
// pressure agree, and the particles carry the pressure the solve found.
#include <algorithm>
#include <cmath>

#include "engine/executor/parallel_region.h"
#include "engine/pressure/cell_stencil.h"
#include "engine/simulation/model.h"

namespace ks {

template <int Dim>
void particle_pressure(Model<Dim>& model) {
  const PressureFields<Dim>& f = *model.pressure_fields;
  Particles<Dim>& particles = model.particles;
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(particles.size());
  parallel_region([&] {
#pragma omp for schedule(static)
    for (std::ptrdiff_t p = 0; p < n; ++p) {
      double pressure = 0.0;
      CellStencil<Dim>(particles.position[p], f.grid).for_each_cell([&](const IVec<Dim>& c, double w) {
        pressure += w * f.pressure[f.grid.cell(c)];
      });
      particles.pressure[p] = std::max(pressure, 0.0);
    }
  });
}

template <int Dim>
void J_from_pressure(Model<Dim>& model) {
  Particles<Dim>& particles = model.particles;
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(particles.size());
  const bool track_F = !particles.deformation_gradient.empty();
  std::visit(
      [&](const auto& eos) {
        parallel_region([&] {
#pragma omp for schedule(static)
          for (std::ptrdiff_t p = 0; p < n; ++p) {
            const double J = eos.J_of_pressure(particles.pressure[p]);
            if (track_F) particles.deformation_gradient[p] *= std::pow(J / particles.J[p], 1.0 / Dim);
            particles.J[p] = J;
          }
        });
      },
      model.eos);
}

}  // namespace ks
