#pragma once
// Cell-averaged J against volumetric locking and checker-boarding: J_cell = sum V_p / sum V0_p over the
// particles in a cell, then every particle takes J_cell (F <- (J_cell / J)^(1/d) F when F is tracked).
// Serial and in array order: deterministic, and cheap next to the transfers.
//
// With a diffusion number theta > 0 (solver.cell_J_diffusion), the cell values are first smoothed from cell
// to cell: J_c += theta sum_d (J_{c-e_d} - 2 J_c + J_{c+e_d}), along each direction where both neighbours
// hold particles. That is delta-SPH's density diffusion (Molteni & Colagrossi 2009, D = delta h c) on the
// cell values: it damps the cell-to-cell J noise that cell averaging leaves and the grid cannot see, leaves
// a field linear across three cells untouched (the hydrostatic column), and skips a direction at a free
// surface or a wall rather than reading a one-sided difference there.
#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "core/fast_floor.h"
#include "state/grid.h"
#include "state/particles.h"

namespace ks {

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
  }

  std::size_t particle_bytes() const { return cell_of_.capacity() * sizeof(int); }
  // Per cell: the sums and J; per occupied cell: its index and the diffused J.
  std::size_t grid_bytes() const {
    return sums_.capacity() * sizeof(sums_[0]) +
           (cell_J_.capacity() + diffused_.capacity()) * sizeof(double) + occupied_.capacity() * sizeof(int);
  }

  // theta: the step's diffusion number (0: plain cell averaging).
  void apply(const Grid<Dim>& grid, Particles<Dim>& particles, double theta = 0.0) {
    const std::size_t n = particles.size();
    cell_of_.resize(n);
    for (std::size_t p = 0; p < n; ++p) {
      int cell = 0;
      for (int d = 0; d < Dim; ++d)
        cell += std::clamp(fast_floor(particles.position[p][d] / grid.h), 0, cells_[d] - 1) * stride_[d];
      cell_of_[p] = cell;
      if (sums_[cell].second == 0.0) occupied_.push_back(cell);
      sums_[cell].first += particles.J[p] * particles.reference_volume[p];
      sums_[cell].second += particles.reference_volume[p];
    }
    for (int cell : occupied_) cell_J_[cell] = sums_[cell].first / sums_[cell].second;
    if (theta > 0.0) diffuse(theta);
    const bool track_F = !particles.deformation_gradient.empty();
    for (std::size_t p = 0; p < n; ++p) {
      const double J_cell = cell_J_[cell_of_[p]];
      if (track_F) particles.deformation_gradient[p] *= std::pow(J_cell / particles.J[p], 1.0 / Dim);
      particles.J[p] = J_cell;
    }
    for (int cell : occupied_) sums_[cell] = {0.0, 0.0};
    occupied_.clear();
  }

 private:
  bool holds_particles(int cell) const { return sums_[cell].second > 0.0; }

  // One explicit (Jacobi) step of the second differences, stable for theta <= 1 / (2 Dim).
  void diffuse(double theta) {
    diffused_.resize(occupied_.size());
    for (std::size_t k = 0; k < occupied_.size(); ++k) {
      const int cell = occupied_[k];
      double second_differences = 0.0;
      for (int d = 0, rest = cell; d < Dim; ++d) {
        const int c = rest % cells_[d];
        rest /= cells_[d];
        if (c == 0 || c == cells_[d] - 1) continue;
        const int below = cell - stride_[d], above = cell + stride_[d];
        if (!holds_particles(below) || !holds_particles(above)) continue;
        second_differences += cell_J_[below] - 2.0 * cell_J_[cell] + cell_J_[above];
      }
      diffused_[k] = cell_J_[cell] + theta * second_differences;
    }
    for (std::size_t k = 0; k < occupied_.size(); ++k) cell_J_[occupied_[k]] = diffused_[k];
  }

  int cells_[Dim], stride_[Dim];
  std::vector<std::pair<double, double>> sums_;  // (sum V, sum V0) per cell
  std::vector<double> cell_J_;                   // per cell, valid where it holds particles
  std::vector<int> cell_of_, occupied_;          // each particle's cell; the cells with particles
  std::vector<double> diffused_;                 // per occupied cell, the diffused J
};

}  // namespace ks
