#pragma once
// The implicit integrator's fields on the MAC layout (engine/pressure/mac_grid.h), kept from step to step
// so that nothing is allocated in the step: the particles' volume, mass and pressure weighted to the cell
// centres, what follows from them (fill fraction, density, the start-of-step pressure), the solved pressure,
// the face velocities before and after the correction, the linear system and its solver, and how the
// last solve went.
#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCore>
#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "engine/pressure/mac_grid.h"

namespace ks {

// The weighted moments of the particles about a cell centre (offsets in cells), for the linear fit of
// their pressures that gives the cell its start-of-step pressure (stages/cell_fields.h).
template <int Dim>
struct PressureMoments {
  // sum w m, sum w m p; sum w m dx, sum w m p dx; sum w m dx dx^T; the particles' lowest and highest p.
  double mass = 0.0, pressure = 0.0;
  Vec<Dim> offset = Vec<Dim>::Zero(), pressure_offset = Vec<Dim>::Zero();
  Mat<Dim> offset_offset = Mat<Dim>::Zero();
  double lowest = std::numeric_limits<double>::infinity(), highest = -lowest;
};

// How the last pressure solve went (series.csv: pressure_iterations, pressure_residual,
// pressure_divergence).
struct PressureSolveStatus {
  int unknowns = 0;       // fluid cells
  int iterations = 0;     // conjugate-gradient iterations
  double residual = 0.0;  // |b - A p| / |b| at the end
  double divergence = 0.0;  // dt max |div v^{n+1}| over the fluid cells: the largest relative volume change
  bool converged = true;
};

template <int Dim>
struct PressureFields {
  // `grid_nodes`: the MPM grid's node count, ghosts included (Grid::node_count).
  PressureFields(double h, const IVec<Dim>& cells, std::size_t grid_nodes) : grid(h, cells) {
    const std::size_t nodes = grid_nodes;
    node_correction.assign(nodes, Vec<Dim>::Zero());
    node_known.assign(nodes, 0);
    node_known_before.assign(nodes, 0);
    const std::size_t n = grid.cell_count();
    for (auto* field : {&volume, &mass, &fill, &density, &previous_pressure, &pressure, &tangent_modulus})
      field->assign(n, 0.0);
    moments.assign(n, PressureMoments<Dim>{});
    unknown.assign(n, -1);
    for (int a = 0; a < Dim; ++a) {
      face_velocity[a].assign(grid.face_count(a), 0.0);
      face_correction[a].assign(grid.face_count(a), 0.0);
      face_coefficient[a].assign(grid.face_count(a), 0.0);
    }
  }

  MacGrid<Dim> grid;
  // Per cell, ghosts included: sum_p w V_p, sum_p w m_p (quadratic B-spline weights at the cell centre, the
  // walls' images folded in); then fill = volume / h^d, density = mass / volume, previous_pressure (the
  // linear fit of the particles' pressures at the centre, from `moments`), the tangent modulus at the
  // cell's J = rho0 / density, and the solved pressure (ghost-fluid extrapolations in air cells next to the
  // fluid, linear extrapolations in the wall ghosts).
  std::vector<double> volume, mass, fill, density, previous_pressure, pressure, tangent_modulus;
  // The fit's moments of the particles themselves, no images.
  std::vector<PressureMoments<Dim>> moments;
  std::vector<int> unknown;  // per cell: its row in the system, -1 for air and ghosts
  std::array<std::vector<double>, Dim> face_velocity, face_correction;  // u*, and -dt grad p / rho
  // dt / (rho_f h^2 theta_f) on a face with liquid on a side, 0 on a wall or between air cells: the
  // system's off-diagonal, and the correction -coefficient h (p_hi - p_lo).
  std::array<std::vector<double>, Dim> face_coefficient;
  // Per MPM grid node: -dt grad p / rho, and which of its axes have it (bit a), this layer and the last
  // (stages/pressure_correction.h).
  std::vector<Vec<Dim>> node_correction;
  std::vector<std::uint8_t> node_known, node_known_before;

  Eigen::SparseMatrix<double> matrix;
  std::vector<Eigen::Triplet<double>> triplets;
  Eigen::VectorXd rhs, solution;
  // Jacobi-preconditioned: docs/physics.md says why not the incomplete Cholesky factorisation.
  Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower, Eigen::DiagonalPreconditioner<double>> solver;
  PressureSolveStatus status;

  std::size_t bytes() const {
    std::size_t doubles = 0;
    for (const auto* field :
         {&volume, &mass, &fill, &density, &previous_pressure, &pressure, &tangent_modulus})
      doubles += field->capacity();
    doubles += moments.capacity() * sizeof(PressureMoments<Dim>) / sizeof(double);
    for (int a = 0; a < Dim; ++a)
      doubles += face_velocity[a].capacity() + face_correction[a].capacity() + face_coefficient[a].capacity();
    doubles += static_cast<std::size_t>(rhs.size() + solution.size());
    const std::size_t matrix_bytes = static_cast<std::size_t>(matrix.nonZeros()) * (sizeof(double) + sizeof(int)) +
                                     static_cast<std::size_t>(matrix.outerSize() + 1) * sizeof(int);
    doubles += node_correction.capacity() * Dim;
    return doubles * sizeof(double) + unknown.capacity() * sizeof(int) +
           node_known.capacity() + node_known_before.capacity() + matrix_bytes +
           triplets.capacity() * sizeof(Eigen::Triplet<double>);
  }
};

}  // namespace ks
