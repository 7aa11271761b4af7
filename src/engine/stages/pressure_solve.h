#pragma once
// The pressure solve of the implicit integrator (docs/physics.md, "The implicit pressure integrator"). On the
// MAC layout (engine/pressure/mac_grid.h), with u* the face velocities of the grid update without pressure
// (the mass-weighted mean of the face's corner nodes), every fluid cell c (fill fraction >= 1/2) obeys the
// backward-Euler continuity equation of a barotropic fluid, dp = -K_t dt div v^{n+1}, with
// v^{n+1} = u* - dt grad p / rho on its faces:
//   (p_c - p_n,c) / (K_t,c dt) + dt / h^2 sum_faces (p_c - p_neighbour) / (rho_f theta_f) = -(div u*)_c
// where p_n is the start-of-step pressure, K_t the EOS's tangent modulus (infinite, and the first term gone,
// for an incompressible fluid), rho_f the face's density (the mean of its cells'), and a wall face carries
// no flux (it is left out). The free surface is p = 0 where the fill fraction is 1/2: across a face to an
// air cell the pressure is 0 at the fraction theta_f = (phi_c - 1/2) / (phi_c - phi_air) of the way to the
// air cell's centre (the ghost-fluid method of Gibou et al. 2002, J. Comput. Phys. 176), held above 0.1.
// The matrix is symmetric positive definite: every row is diagonally dominant, strictly so with the
// compressibility term or a free-surface face; a fluid region of an incompressible fluid that touches no
// air is closed, its pressure defined up to a constant, which a small multiple of the diagonal fixes.
// Solved by conjugate gradients with the Jacobi preconditioner, serial: the same
// bits for any thread count. Then the face corrections -dt grad p / rho, and the solved pressure extended
// for interpolation: in air cells next to the fluid by the ghost-fluid line through p = 0, in the walls'
// ghost cells linearly.
#include <algorithm>
#include <cmath>
#include <fmt/format.h>

#include "engine/core/index_box.h"
#include "engine/simulation/model.h"

namespace ks {

namespace detail {

constexpr double min_surface_fraction = 0.1;
constexpr double liquid_fill = 0.5;

template <int Dim>
bool is_liquid(const PressureFields<Dim>& f, const IVec<Dim>& c) {
  return f.grid.is_interior(c) && f.fill[f.grid.cell(c)] >= liquid_fill;
}

// theta of the face between liquid cell c and air cell a.
template <int Dim>
double surface_fraction(const PressureFields<Dim>& f, int c, int a) {
  const double inside = f.fill[c] - liquid_fill, outside = f.fill[a] - liquid_fill;
  return std::max(inside / (inside - outside), min_surface_fraction);
}

// u* on every face: the mass-weighted mean of the normal velocity at the face's 2^(d-1) corner nodes.
template <int Dim>
void face_velocities(Model<Dim>& model) {
  PressureFields<Dim>& f = *model.pressure_fields;
  const Grid<Dim>& grid = model.grid;
  for (int a = 0; a < Dim; ++a) {
    IVec<Dim> hi = f.grid.cells() - IVec<Dim>::Ones();
    hi[a] = f.grid.cells()[a];
    for_each_index_in_box<Dim>(IVec<Dim>::Zero(), hi, [&](const IVec<Dim>& c) {
      double momentum = 0.0, mass = 0.0;
      for (int k = 0; k < (1 << (Dim - 1)); ++k) {  // the corners: the node c plus 0/1 along the other axes
        IVec<Dim> node = c;
        for (int d = 0, bit = 0; d < Dim; ++d)
          if (d != a) node[d] += (k >> bit++) & 1;
        const int i = grid.index(node);
        momentum += grid.mass[i] * grid.velocity_new[i][a];
        mass += grid.mass[i];
      }
      f.face_velocity[a][f.grid.face(a, c)] = f.grid.is_wall_face(a, c) || mass <= 0.0 ? 0.0 : momentum / mass;
    });
  }
}

// f(axis, face, the cell below it, the cell above it) for every face that is not on a wall.
template <int Dim, class F>
void for_each_inner_face(const MacGrid<Dim>& grid, F&& f) {
  for (int a = 0; a < Dim; ++a) {
    IVec<Dim> lo = IVec<Dim>::Zero(), hi = grid.cells() - IVec<Dim>::Ones();
    lo[a] = 1;
    hi[a] = grid.cells()[a] - 1;
    for_each_index_in_box(lo, hi, [&](const IVec<Dim>& c) {
      IVec<Dim> below = c;
      --below[a];
      f(a, grid.face(a, c), grid.cell(below), grid.cell(c));
    });
  }
}

// dt / (rho_f h^2 theta) on every face with liquid on a side: between two liquid cells rho_f is their mean
// density and theta 1; between a liquid and an air cell rho_f is the liquid's and theta its surface fraction.
template <int Dim>
void face_coefficients(PressureFields<Dim>& f, double dt) {
  const double h = f.grid.h();
  for (int a = 0; a < Dim; ++a) std::fill(f.face_coefficient[a].begin(), f.face_coefficient[a].end(), 0.0);
  for_each_inner_face(f.grid, [&](int a, int face, int lo, int hi) {
    const bool lo_liquid = f.unknown[lo] >= 0, hi_liquid = f.unknown[hi] >= 0;
    if (!lo_liquid && !hi_liquid) return;
    double rho, theta = 1.0;
    if (lo_liquid && hi_liquid) {
      rho = 0.5 * (f.density[lo] + f.density[hi]);
    } else {
      const int liquid = lo_liquid ? lo : hi, air = lo_liquid ? hi : lo;
      rho = f.density[liquid];
      theta = surface_fraction(f, liquid, air);
    }
    f.face_coefficient[a][face] = dt / (rho * h * h * theta);
  });
}

// Marks every row of a fluid region `open` when one of its rows is (a free-surface face or the
// compressibility term): what stays closed is a region whose pressure the system fixes only up to a constant.
template <int Dim>
void open_regions(const PressureFields<Dim>& f, std::vector<bool>& closed) {
  const MacGrid<Dim>& grid = f.grid;
  std::vector<int> cell_of_row(closed.size());
  grid.for_each_interior_cell([&](const IVec<Dim>& c) {
    const int row = f.unknown[grid.cell(c)];
    if (row >= 0) cell_of_row[row] = grid.cell(c);
  });
  std::vector<int> region(closed.size(), -1), stack;
  for (int start = 0; start < static_cast<int>(closed.size()); ++start) {
    if (region[start] >= 0) continue;
    std::vector<int> members;
    bool open = false;
    stack.assign(1, start);
    region[start] = start;
    while (!stack.empty()) {
      const int row = stack.back();
      stack.pop_back();
      members.push_back(row);
      open = open || !closed[row];
      for (int a = 0; a < Dim; ++a)
        for (const int step : {-grid.cell_stride(a), grid.cell_stride(a)}) {
          const int next = f.unknown[cell_of_row[row] + step];
          if (next >= 0 && region[next] < 0) region[next] = start, stack.push_back(next);
        }
    }
    for (const int row : members) closed[row] = !open;
  }
}

// The divergence of cell c: the outflow of its faces' u* (and of their corrections when `corrected`) / h.
template <int Dim>
double cell_divergence(const PressureFields<Dim>& f, const IVec<Dim>& c, bool corrected) {
  double divergence = 0.0;
  for (int a = 0; a < Dim; ++a)
    for (int side = 0; side < 2; ++side) {
      IVec<Dim> face = c;
      face[a] += side;
      const int k = f.grid.face(a, face);
      const double outflow = f.face_velocity[a][k] + (corrected ? f.face_correction[a][k] : 0.0);
      divergence += (side ? 1.0 : -1.0) * outflow / f.grid.h();
    }
  return divergence;
}

// The solved pressure on the cells, extended for interpolation (air cells next to the fluid: the mean of
// their ghost-fluid extrapolations p_c (theta - 1) / theta; wall ghosts: linear), the face corrections and
// the divergence the corrected faces leave.
template <int Dim>
void set_pressure_and_corrections(Model<Dim>& model) {
  PressureFields<Dim>& f = *model.pressure_fields;
  const MacGrid<Dim>& grid = f.grid;
  const double dt = model.dt, h = grid.h();
  std::fill(f.pressure.begin(), f.pressure.end(), 0.0);
  grid.for_each_interior_cell([&](const IVec<Dim>& c) {
    const int i = grid.cell(c);
    if (f.unknown[i] >= 0) f.pressure[i] = f.solution[f.unknown[i]];
  });
  grid.for_each_interior_cell([&](const IVec<Dim>& c) {
    const int i = grid.cell(c);
    if (f.unknown[i] >= 0) return;
    double sum = 0.0;
    int sharing = 0;
    for (int a = 0; a < Dim; ++a)
      for (const int step : {-1, 1}) {
        IVec<Dim> n = c;
        n[a] += step;
        if (!is_liquid(f, n)) continue;
        const int liquid = grid.cell(n);
        const double theta = surface_fraction(f, liquid, i);
        sum += f.pressure[liquid] * (theta - 1.0) / theta;
        ++sharing;
      }
    if (sharing > 0) f.pressure[i] = sum / sharing;
  });
  grid.extrapolate_into_ghosts(f.pressure);
  for (int a = 0; a < Dim; ++a) std::fill(f.face_correction[a].begin(), f.face_correction[a].end(), 0.0);
  const auto solved = [&](int cell) { return f.unknown[cell] >= 0 ? f.pressure[cell] : 0.0; };
  for_each_inner_face(grid, [&](int a, int face, int lo, int hi) {
    f.face_correction[a][face] = -f.face_coefficient[a][face] * h * (solved(hi) - solved(lo));
  });
  double largest = 0.0;
  grid.for_each_interior_cell([&](const IVec<Dim>& c) {
    if (f.unknown[grid.cell(c)] < 0) return;
    largest = std::max(largest, std::abs(cell_divergence(f, c, true)));
  });
  f.status.divergence = dt * largest;
}

}  // namespace detail

// Assembles and solves the system, sets the face corrections and the status (Model::failure when the
// solve does not converge).
template <int Dim>
void pressure_solve(Model<Dim>& model) {
  PressureFields<Dim>& f = *model.pressure_fields;
  const MacGrid<Dim>& grid = f.grid;
  const double dt = model.dt;
  detail::face_velocities(model);
  int unknowns = 0;
  std::fill(f.unknown.begin(), f.unknown.end(), -1);
  grid.for_each_interior_cell([&](const IVec<Dim>& c) {
    if (detail::is_liquid(f, c)) f.unknown[grid.cell(c)] = unknowns++;
  });
  detail::face_coefficients(f, dt);
  f.triplets.clear();
  f.rhs.setZero(unknowns);
  f.solution.setZero(unknowns);
  std::vector<double> diagonal(unknowns, 0.0);
  std::vector<bool> closed(unknowns, true);  // no free-surface face in its reach (settled below)
  grid.for_each_interior_cell([&](const IVec<Dim>& c) {
    const int i = grid.cell(c), row = f.unknown[i];
    if (row < 0) return;
    for (int a = 0; a < Dim; ++a)
      for (int side = 0; side < 2; ++side) {
        IVec<Dim> face = c;
        face[a] += side;
        const double coefficient = f.face_coefficient[a][grid.face(a, face)];
        if (coefficient == 0.0) continue;
        diagonal[row] += coefficient;
        const int other = f.unknown[i + (side ? 1 : -1) * grid.cell_stride(a)];
        if (other < 0)
          closed[row] = false;
        else if (other < row)
          f.triplets.emplace_back(row, other, -coefficient);
      }
    f.rhs[row] = -detail::cell_divergence(f, c, false);
    f.solution[row] = f.previous_pressure[i];
    if (!model.material.incompressible()) {
      const double compliance = 1.0 / (f.tangent_modulus[i] * dt);
      diagonal[row] += compliance;
      f.rhs[row] += compliance * f.previous_pressure[i];
      closed[row] = false;
    }
  });
  // A closed region: every cell reached from one without a free surface or compressibility term.
  detail::open_regions(f, closed);
  for (int row = 0; row < unknowns; ++row)
    f.triplets.emplace_back(row, row, diagonal[row] * (closed[row] ? 1.0 + 1e-10 : 1.0));
  f.matrix.resize(unknowns, unknowns);
  f.matrix.setFromTriplets(f.triplets.begin(), f.triplets.end());
  PressureSolveStatus& status = f.status;
  status = {.unknowns = unknowns};
  if (unknowns > 0) {
    f.solver.setTolerance(model.solver.pressure_tolerance);
    f.solver.setMaxIterations(model.solver.pressure_max_iterations);
    f.solver.compute(f.matrix);
    const Eigen::VectorXd guess = f.solution;
    f.solution = f.solver.solveWithGuess(f.rhs, guess);
    status.iterations = static_cast<int>(f.solver.iterations());
    status.residual = f.solver.error();
    status.converged = f.solver.info() == Eigen::Success;
  }
  if (!status.converged)
    model.failure = fmt::format(
        "the pressure solve did not converge: relative residual {:.3g} after {} iterations (solver.pressure_tolerance "
        "{:.3g}, solver.pressure_max_iterations {}), {} fluid cells",
        status.residual, status.iterations, model.solver.pressure_tolerance, model.solver.pressure_max_iterations,
        unknowns);
  detail::set_pressure_and_corrections(model);
}

}  // namespace ks
