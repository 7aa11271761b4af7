#pragma once
// Two measures of how far the particle pressures are from a smooth, hydrostatic field, both scaled by
// rho0 g H (analysis/scene_scales.h):
//   checkerboard index  RMS over the particles of (P_p - P~_p) / (rho0 g H), with P~ the pressure smoothed
//                       by a quadratic B-spline projection onto the nodes and back
//                       (P_i = sum_p w_ip m_p P_p / sum_p w_ip m_p, P~_p = sum_i w_ip P_i / sum_i w_ip over
//                       nodes with mass): the cell-scale oscillation a smooth field does not have. The
//                       kernel is fixed, whatever the scheme's, so that variants are measured alike.
//   hydrostatic error   RMS of (P_p - P_hyd) / (rho0 g H), P_hyd the column-weight reference of
//                       PROBLEM.md (analysis/hydrostatic.h); near 0 only for water at rest.
// The pressure-noise probe and the run's late-time metrics both measure through this class.
#include <cmath>
#include <vector>

#include "analysis/hydrostatic.h"
#include "analysis/scene_scales.h"
#include "kernels/quadratic_bspline.h"
#include "kernels/stencil.h"
#include "stepper/simulation.h"

namespace ks {

struct PressureNoiseValues {
  double checkerboard_index = 0.0, hydrostatic_error = 0.0;  // both over rho0 g H
};

template <int Dim>
class PressureNoise {
 public:
  PressureNoise(const Scene& scene, const SceneScales& scales)
      : scales_(scales), layer_(scene.cell_size / scene.bodies.front().particles_per_cell) {}

  // Reads the simulation only; keeps its work arrays between calls (no allocation after the first).
  PressureNoiseValues measure(const Simulation<Dim>& sim) {
    const Particles<Dim>& particles = sim.particles();
    sim.particle_pressures(pressure_);
    smooth(sim);
    const std::vector<double> reference = column_weight_pressure(particles, sim.grid().h, layer_, scales_.g);
    double noise = 0.0, error = 0.0;
    for (std::size_t p = 0; p < particles.size(); ++p) {
      noise += (pressure_[p] - smoothed_[p]) * (pressure_[p] - smoothed_[p]);
      error += (pressure_[p] - reference[p]) * (pressure_[p] - reference[p]);
    }
    const double n = static_cast<double>(particles.size());
    return {std::sqrt(noise / n) / scales_.hydrostatic_scale,
            std::sqrt(error / n) / scales_.hydrostatic_scale};
  }

 private:
  void smooth(const Simulation<Dim>& sim) {
    const Grid<Dim>& grid = sim.grid();
    const Particles<Dim>& particles = sim.particles();
    const QuadraticBSplineKernel kernel;
    nodal_mass_.assign(grid.node_count(), 0.0);
    nodal_pressure_.assign(grid.node_count(), 0.0);
    for (std::size_t p = 0; p < particles.size(); ++p) {
      const Stencil<Dim, QuadraticBSplineKernel> stencil(kernel, particles.position[p], grid.h, grid.cells);
      const int base = grid.index(stencil.base);
      const double m = particles.mass[p], mP = m * pressure_[p];
      stencil.for_each_node(grid.stride, [&](int offset, double w, const Vec<Dim>&, const Vec<Dim>&) {
        nodal_mass_[base + offset] += w * m;
        nodal_pressure_[base + offset] += w * mP;
      });
    }
    smoothed_.resize(particles.size());
    const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(particles.size());
#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t p = 0; p < n; ++p) {
      const Stencil<Dim, QuadraticBSplineKernel> stencil(kernel, particles.position[p], grid.h, grid.cells);
      const int base = grid.index(stencil.base);
      double sum = 0.0, weight = 0.0;
      stencil.for_each_node(grid.stride, [&](int offset, double w, const Vec<Dim>&, const Vec<Dim>&) {
        const int i = base + offset;
        if (nodal_mass_[i] > 0.0) sum += w * nodal_pressure_[i] / nodal_mass_[i], weight += w;
      });
      smoothed_[p] = weight > 0.0 ? sum / weight : pressure_[p];
    }
  }

  SceneScales scales_;
  double layer_;  // the thickness of one particle layer, h / ppc
  std::vector<double> pressure_, smoothed_, nodal_mass_, nodal_pressure_;
};

}  // namespace ks
