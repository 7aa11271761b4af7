#pragma once
// Two measures of how far the particle pressures are from a smooth, hydrostatic field, both scaled by
// rho0 g H (analysis/scene_scales.h):
//   checkerboard index  RMS over the particles of (P_p - P~_p) / (rho0 g H), with P~ the pressure smoothed
//                       by a quadratic B-spline projection onto the nodes and back
//                       (P_i = sum_p w_ip m_p P_p / sum_p w_ip m_p, P~_p = sum_i w_ip P_i / sum_i w_ip over
//                       nodes with mass): the cell-scale oscillation a smooth field does not have. The
//                       kernel is fixed, whatever the scheme's, so that variants are measured alike.
//   hydrostatic error   RMS of (P_p - P_hyd) / (rho0 g H), P_hyd the column-weight reference of
//                       docs/physics.md (analysis/hydrostatic.h); near 0 only for water at rest.
//   dynamic hydrostatic error  the same against the dynamic column weight (each mass above weighing
//                       m (|g| + a), a its upward acceleration), when the accelerations are given: what
//                       is left of the error once a slosh's accelerations are accounted for.
// and one of the packing the pressures come from:
//   packing over-fill   the volume-weighted mean over the nodes of max(phi_i - 1, 0), with
//                       phi_i = sum_p w_ip J_p V0_p / h^d the volume fraction the particles claim (walls
//                       folded by their images): 0 while the particles fill the space their volumes say,
//                       whatever their compression; particles packed closer than J says raise it
//                       (stages/packing_correction.h).
// The pressure-noise probe and the run's late-time metrics both measure through this class.
#include <algorithm>
#include <cmath>
#include <optional>
#include <vector>

#include "engine/analysis/hydrostatic.h"
#include "engine/analysis/scene_scales.h"
#include "engine/boundary/symmetry_planes.h"
#include "engine/executor/parallel_region.h"
#include "engine/kernels/quadratic_bspline.h"
#include "engine/kernels/stencil.h"
#include "engine/simulation/simulation.h"

namespace ks {

struct PressureNoiseValues {
  double checkerboard_index = 0.0, hydrostatic_error = 0.0;  // both over rho0 g H
  std::optional<double> dynamic_hydrostatic_error;           // over rho0 g H, when accelerations are given
  double packing_overfill = 0.0;
};

template <int Dim>
class PressureNoise {
 public:
  PressureNoise(const Scene& scene, const SceneScales& scales)
      : scales_(scales), layer_(scene.cell_size / scene.bodies.front().particles_per_cell) {}

  // Reads the simulation only; keeps its work arrays between calls (no allocation after the first).
  // `vertical_acceleration`, per particle in the simulation's order (upward, m/s^2), adds the dynamic
  // hydrostatic error.
  PressureNoiseValues measure(const Simulation<Dim>& sim,
                              const std::vector<double>* vertical_acceleration = nullptr) {
    const Particles<Dim>& particles = sim.particles();
    sim.particle_pressures(pressure_);
    PressureNoiseValues values;
    values.packing_overfill = smooth(sim);
    auto rms_error = [&](const std::vector<double>& reference) {
      double sum = 0.0;
      for (std::size_t p = 0; p < particles.size(); ++p)
        sum += (pressure_[p] - reference[p]) * (pressure_[p] - reference[p]);
      return std::sqrt(sum / static_cast<double>(particles.size())) / scales_.hydrostatic_scale;
    };
    values.checkerboard_index = rms_error(smoothed_);
    values.hydrostatic_error = rms_error(column_weight_pressure(particles, sim.grid().h, layer_, scales_.g));
    if (vertical_acceleration) {
      load_.resize(particles.size());
      for (std::size_t p = 0; p < particles.size(); ++p) load_[p] = scales_.g + (*vertical_acceleration)[p];
      values.dynamic_hydrostatic_error =
          rms_error(column_weight_pressure(particles, sim.grid().h, layer_, load_));
    }
    return values;
  }

 private:
  // Fills smoothed_ and returns the packing over-fill (both from one scatter).
  double smooth(const Simulation<Dim>& sim) {
    const Grid<Dim>& grid = sim.grid();
    const Particles<Dim>& particles = sim.particles();
    const QuadraticBSplineKernel kernel;
    nodal_mass_.assign(grid.node_count(), 0.0);
    nodal_pressure_.assign(grid.node_count(), 0.0);
    nodal_volume_.assign(grid.node_count(), 0.0);
    for (std::size_t p = 0; p < particles.size(); ++p) {
      const Stencil<Dim, QuadraticBSplineKernel> stencil(kernel, particles.position[p], grid.h, grid.cells);
      const int base = grid.index(stencil.base);
      const double m = particles.mass[p], mP = m * pressure_[p];
      const double V = particles.J[p] * particles.reference_volume[p];
      stencil.for_each_node(grid.stride, [&](int offset, double w, const Vec<Dim>&, const Vec<Dim>&) {
        nodal_mass_[base + offset] += w * m;
        nodal_pressure_[base + offset] += w * mP;
        nodal_volume_[base + offset] += w * V;
      });
    }
    fold_into_domain(grid, nodal_volume_);
    const double cell_volume = std::pow(grid.h, Dim);
    double claimed = 0.0, overfilled = 0.0;
    // The ghosts' share is folded onto their mirror nodes.
    grid.for_each_physical_node([&](int i) {
      const double volume = nodal_volume_[i];
      claimed += volume;
      overfilled += volume * std::max(volume / cell_volume - 1.0, 0.0);
    });
    smoothed_.resize(particles.size());
    const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(particles.size());
    parallel_region([&] {
#pragma omp for schedule(static)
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
    });
    return claimed > 0.0 ? overfilled / claimed : 0.0;
  }

  SceneScales scales_;
  double layer_;  // the thickness of one particle layer, h / ppc
  std::vector<double> pressure_, smoothed_, load_, nodal_mass_, nodal_pressure_, nodal_volume_;
};

}  // namespace ks
