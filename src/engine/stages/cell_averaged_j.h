#pragma once
// Cell-averaged J against volumetric locking and checker-boarding: J_cell = sum V_p / sum V0_p over the
// particles in a cell, then every particle takes J_cell (F <- (J_cell / J)^(1/d) F when F is tracked).
// Serial and in array order: deterministic, and cheap next to the transfers.
//
// With a diffusion number theta > 0 (solver.cell_J_diffusion), the cell values are then smoothed from cell
// to cell, once a step: delta-SPH's density diffusion (Molteni & Colagrossi 2009, D = delta h c) on the cell
// values, in flux form on the faces between two cells that hold particles,
//   F_ab = theta min(V0_a, V0_b) (J_b - J_a - dJ_ab),   J_a += F_ab / V0_a,   J_b -= F_ab / V0_b,
// with V0 a cell's reference volume and dJ_ab = -rho0 g . (x_b - x_a) (1/K_t,a + 1/K_t,b) / 2 the difference
// hydrostatic balance keeps between the cells' volume centroids (dJ/dz = rho0 g / K_t going up; Antuono et
// al. 2010 take the hydrostatic part out of the diffused difference the same way). So sum V0 J is kept (no
// volume from nowhere), sum V0 W(J) can only fall (the fluxes are symmetric: a damping, never a source), a
// column at rest is left as it is, and a free surface or a wall, having no face, takes no flux. Stable and
// free of new extremes for theta <= 1 / (2 Dim).
#include <algorithm>
#include <cmath>
#include <utility>
#include <variant>
#include <vector>

#include "engine/core/fast_floor.h"
#include "engine/state/grid.h"
#include "engine/state/particles.h"

namespace ks {

template <int Dim>
struct Model;

template <int Dim>
class CellAveragedJ {
 public:
  explicit CellAveragedJ(const Grid<Dim>& grid) {
    std::size_t count = 1;
    for (int d = 0; d < Dim; ++d) {
      cells_[d] = grid.cells[d];
      stride_[d] = static_cast<int>(count);
      count *= grid.cells[d];
    }
    sums_.assign(count, {0.0, 0.0});
    cell_J_.assign(count, 0.0);
    slot_of_.assign(count, 0);
  }

  std::size_t particle_bytes() const { return cell_of_.capacity() * sizeof(int); }
  // Per cell: the sums and J; per occupied cell: its index, centroid, compliance and change of J.
  std::size_t grid_bytes() const {
    return sums_.capacity() * sizeof(sums_[0]) + cell_J_.capacity() * sizeof(double) +
           (occupied_.capacity() + slot_of_.capacity()) * sizeof(int) +
           centroid_.capacity() * sizeof(Vec<Dim>) +
           (compliance_.capacity() + change_.capacity()) * sizeof(double);
  }

  // Plain cell averaging.
  void apply(const Grid<Dim>& grid, Particles<Dim>& particles) {
    apply(grid, particles, 0.0, Vec<Dim>::Zero(), [](double) { return 0.0; });
  }

  // theta: the step's diffusion number; rho0_g: the reference density times gravity; compliance(J):
  // 1 / K_t(J) of the fluid's EOS.
  template <class Compliance>
  void apply(const Grid<Dim>& grid, Particles<Dim>& particles, double theta, const Vec<Dim>& rho0_g,
             const Compliance& compliance) {
    const std::size_t n = particles.size();
    const bool diffusing = theta > 0.0;
    cell_of_.resize(n);
    for (std::size_t p = 0; p < n; ++p) {
      int cell = 0;
      for (int d = 0; d < Dim; ++d)
        cell += std::clamp(fast_floor(particles.position[p][d] / grid.h), 0, cells_[d] - 1) * stride_[d];
      cell_of_[p] = cell;
      if (sums_[cell].second == 0.0) {
        if (diffusing) slot_of_[cell] = static_cast<int>(occupied_.size());
        occupied_.push_back(cell);
        if (diffusing) centroid_.push_back(Vec<Dim>::Zero());
      }
      const double V0 = particles.reference_volume[p];
      sums_[cell].first += particles.J[p] * V0;
      sums_[cell].second += V0;
      if (diffusing) centroid_[slot_of_[cell]] += V0 * particles.position[p];
    }
    for (int cell : occupied_) cell_J_[cell] = sums_[cell].first / sums_[cell].second;
    if (diffusing) diffuse(theta, rho0_g, compliance);
    const bool track_F = !particles.deformation_gradient.empty();
    for (std::size_t p = 0; p < n; ++p) {
      const double J_cell = cell_J_[cell_of_[p]];
      if (track_F) particles.deformation_gradient[p] *= std::pow(J_cell / particles.J[p], 1.0 / Dim);
      particles.J[p] = J_cell;
    }
    for (int cell : occupied_) sums_[cell] = {0.0, 0.0};
    occupied_.clear();
    centroid_.clear();
  }

 private:
  bool holds_particles(int cell) const { return sums_[cell].second > 0.0; }

  // One explicit step of the face fluxes, each face once (from the cell below it along d), in the order of
  // the occupied cells: the same sums whatever the threads.
  template <class Compliance>
  void diffuse(double theta, const Vec<Dim>& rho0_g, const Compliance& compliance) {
    const std::size_t count = occupied_.size();
    compliance_.resize(count);
    change_.assign(count, 0.0);
    for (std::size_t k = 0; k < count; ++k) {
      centroid_[k] /= sums_[occupied_[k]].second;
      compliance_[k] = compliance(cell_J_[occupied_[k]]);
    }
    for (std::size_t a = 0; a < count; ++a) {
      const int cell = occupied_[a];
      const double V0_a = sums_[cell].second;
      for (int d = 0, rest = cell; d < Dim; ++d) {
        const int c = rest % cells_[d];
        rest /= cells_[d];
        const int above = cell + stride_[d];
        if (c == cells_[d] - 1 || !holds_particles(above)) continue;
        const std::size_t b = static_cast<std::size_t>(slot_of_[above]);
        const double V0_b = sums_[above].second;
        const double hydrostatic =
            -rho0_g.dot(centroid_[b] - centroid_[a]) * 0.5 * (compliance_[a] + compliance_[b]);
        const double flux = theta * std::min(V0_a, V0_b) * (cell_J_[above] - cell_J_[cell] - hydrostatic);
        change_[a] += flux / V0_a;
        change_[b] -= flux / V0_b;
      }
    }
    for (std::size_t k = 0; k < count; ++k) cell_J_[occupied_[k]] += change_[k];
  }

  int cells_[Dim], stride_[Dim];
  std::vector<std::pair<double, double>> sums_;  // (sum V, sum V0) per cell
  std::vector<double> cell_J_;                   // per cell, valid where it holds particles
  std::vector<int> cell_of_, occupied_;          // each particle's cell; the cells with particles
  // Diffusing only: per cell, its place among the occupied; per occupied cell, the volume centroid (sum
  // V0 x, then divided), 1 / K_t, and the step's change of J.
  std::vector<int> slot_of_;
  std::vector<Vec<Dim>> centroid_;
  std::vector<double> compliance_, change_;
};

// Stage: every particle takes its cell's J, smoothed from cell to cell with the diffusion number
// theta = delta min(CFL_eff, 1) (delta-SPH's D dt / h^2 with D = delta h c), held under the explicit limit
// 1 / (2 d).
template <int Dim>
void cell_averaged_J_update(Model<Dim>& model) {
  const double theta =
      std::min(model.solver.cell_J_diffusion * std::min(model.effective_cfl, 1.0), 0.5 / Dim);
  std::visit(
      [&](const auto& eos) {
        model.cell_averaged_J->apply(model.grid, model.particles, theta,
                                     model.material.density * model.gravity,
                                     [&](double J) { return 1.0 / eos.tangent_bulk_modulus(J); });
      },
      model.eos);
}

}  // namespace ks
