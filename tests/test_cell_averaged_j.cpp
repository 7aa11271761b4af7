// Cell-averaged J (engine/stages/cell_averaged_j.h): each particle takes its cell's volume-weighted mean J;
// the optional cell-to-cell diffusion damps a checkerboard of cell values at the rate of its face fluxes,
// keeps the volume sum V0 J, makes no new extremes, and leaves a column at rest untouched.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <functional>
#include <vector>

#include "engine/materials/power_law_eos.h"
#include "engine/stages/cell_averaged_j.h"

namespace {

constexpr double h = 0.01;

// 2 x 2 particles in each of the cells [0, nx) x [0, ny) of a 10 x 10 grid, J from j(cell x, cell y, k).
ks::Particles<2> block(int nx, int ny, const std::function<double(int, int, int)>& j) {
  ks::Particles<2> particles;
  for (int cy = 0; cy < ny; ++cy)
    for (int cx = 0; cx < nx; ++cx)
      for (int k = 0; k < 4; ++k) {
        particles.position.emplace_back((cx + 0.25 + 0.5 * (k % 2)) * h, (cy + 0.25 + 0.5 * (k / 2)) * h);
        particles.reference_volume.push_back(0.25 * h * h * (1.0 + 0.1 * k));  // unequal volumes
        particles.J.push_back(j(cx, cy, k));
      }
  return particles;
}

int cell_x(const ks::Particles<2>& particles, std::size_t p) {
  return static_cast<int>(particles.position[p][0] / h);
}
int cell_y(const ks::Particles<2>& particles, std::size_t p) {
  return static_cast<int>(particles.position[p][1] / h);
}

// The particles for which keep(p) holds, with their positions, volumes and J.
ks::Particles<2> only(const ks::Particles<2>& particles, const std::function<bool(std::size_t)>& keep) {
  ks::Particles<2> kept;
  for (std::size_t p = 0; p < particles.size(); ++p) {
    if (!keep(p)) continue;
    kept.position.push_back(particles.position[p]);
    kept.reference_volume.push_back(particles.reference_volume[p]);
    kept.J.push_back(particles.J[p]);
  }
  return kept;
}

}  // namespace

TEST_CASE("cell-averaged J gives every particle its cell's volume-weighted mean J", "[cell_J]") {
  const ks::Grid<2> grid(h, ks::IVec<2>(10, 10));
  ks::CellAveragedJ<2> averaging(grid);
  ks::Particles<2> particles =
      block(3, 2, [](int cx, int cy, int k) { return 1.0 + 0.01 * (cx + 3 * cy) + 0.001 * k; });
  averaging.apply(grid, particles);
  // weights 1, 1.1, 1.2, 1.3 of 4.6: sum_k w_k 0.001 k / 4.6 = 0.001 * 7.4 / 4.6
  for (std::size_t p = 0; p < particles.size(); ++p)
    CHECK(particles.J[p] ==
          Approx(1.0 + 0.01 * (cell_x(particles, p) + 3 * cell_y(particles, p)) + 0.001 * 7.4 / 4.6)
              .epsilon(1e-14));
}

TEST_CASE("the cell-to-cell J diffusion leaves a column at rest as it is", "[cell_J]") {
  const ks::Grid<2> grid(h, ks::IVec<2>(10, 10));
  ks::CellAveragedJ<2> averaging(grid);
  const ks::Vec<2> rho0_g(0.0, -1000.0 * 9.81);
  SECTION("constant K_t: J linear in depth, the top row half full (a free surface inside a cell)") {
    // J = 1 - rho0 g (H - y) / K_t, exactly linear, 6 x 5 cells against the walls x = 0 and y = 0.
    const double K = 1e5, H = 4.5 * h;
    const ks::Particles<2> particles = block(6, 5, [](int, int, int) { return 1.0; });
    ks::Particles<2> column = only(particles, [&](std::size_t p) { return particles.position[p][1] <= H; });
    for (std::size_t p = 0; p < column.size(); ++p)
      column.J[p] = 1.0 - 1000.0 * 9.81 * (H - column.position[p][1]) / K;
    ks::Particles<2> averaged = column;
    averaging.apply(grid, averaged);
    averaging.apply(grid, column, 0.25, rho0_g, [&](double) { return 1.0 / K; });
    for (std::size_t p = 0; p < column.size(); ++p)
      CHECK(column.J[p] == Approx(averaged.J[p]).epsilon(1e-14));
  }
  SECTION("the power law at 15 kPa: J from the EOS's own hydrostatic balance") {
    // K_t varies with depth; the trapezoid of 1 / K_t between two centroids is exact to its curvature.
    const ks::PowerLawEos eos(15e3, 7.0);
    const double H = 8 * h;
    ks::Particles<2> column = block(6, 8, [](int, int, int) { return 1.0; });
    for (std::size_t p = 0; p < column.size(); ++p)
      column.J[p] = eos.hydrostatic_J(1000.0 * 9.81 * (H - column.position[p][1]));
    ks::Particles<2> averaged = column;
    averaging.apply(grid, averaged);
    const double theta = 0.25;
    averaging.apply(grid, column, theta, rho0_g, [&](double J) { return 1.0 / eos.tangent_bulk_modulus(J); });
    // Against what a cell-to-cell difference of the column would diffuse: theta rho0 g h / K_t.
    const double column_step = theta * 1000.0 * 9.81 * h / eos.tangent_bulk_modulus(1.0);
    for (std::size_t p = 0; p < column.size(); ++p)
      CHECK(std::abs(column.J[p] - averaged.J[p]) < 1e-5 * column_step);
  }
}

TEST_CASE("the cell-to-cell J diffusion keeps the volume, damps, and makes no new extremes", "[cell_J]") {
  const ks::Grid<2> grid(h, ks::IVec<2>(10, 10));
  ks::CellAveragedJ<2> averaging(grid);
  // An irregular body: cells holding 1 to 4 particles of unequal volumes, J scattered by 1e-3.
  const ks::Particles<2> particles = block(
      7, 6, [](int cx, int cy, int k) { return 1.0 + 1e-3 * std::sin(1.7 * cx + 2.3 * cy * cy + 0.9 * k); });
  const ks::Particles<2> body = only(particles, [&](std::size_t p) {  // 1..4 particles a cell; a hole
    const int cx = cell_x(particles, p), cy = cell_y(particles, p), k = static_cast<int>(p % 4);
    return k <= (cx * 3 + cy * 5) % 4 && !(cx == 3 && cy == 2);
  });
  const auto volume = [&](const ks::Particles<2>& b) {
    double sum = 0.0;
    for (std::size_t p = 0; p < b.size(); ++p) sum += b.reference_volume[p] * b.J[p];
    return sum;
  };
  const auto energy = [&](const ks::Particles<2>& b) {  // a convex W(J)
    double sum = 0.0;
    for (std::size_t p = 0; p < b.size(); ++p) sum += b.reference_volume[p] * (b.J[p] - 1.0) * (b.J[p] - 1.0);
    return sum;
  };
  ks::Particles<2> averaged = body;
  averaging.apply(grid, averaged);
  const auto [low, high] = std::minmax_element(averaged.J.begin(), averaged.J.end());
  ks::Particles<2> diffused = averaged;
  // With gravity: the hydrostatic part shifts the fluxes, the volume is kept all the same.
  averaging.apply(grid, diffused, 0.25, ks::Vec<2>(0.0, -9810.0), [](double) { return 1e-6; });
  CHECK(volume(diffused) == Approx(volume(averaged)).epsilon(1e-15));
  diffused = averaged;
  averaging.apply(grid, diffused, 0.25, ks::Vec<2>::Zero(), [](double) { return 1e-6; });
  CHECK(volume(diffused) == Approx(volume(averaged)).epsilon(1e-15));
  CHECK(energy(diffused) < 0.9 * energy(averaged));
  for (double J : diffused.J) {
    CHECK(J >= *low);
    CHECK(J <= *high);
  }
  // A column one cell wide with its top and bottom cells raised: the form that skipped a direction without
  // two neighbours (the first version) pulled the cells next to them up and left them as they were, making
  // volume and stored energy from nothing (the real-water kick of reports/kinematic-anomaly.md).
  ks::Particles<2> column =
      block(1, 6, [](int, int cy, int) { return cy == 0 || cy == 5 ? 1.0 + 1e-4 : 1.0; });
  ks::Particles<2> column_diffused = column;
  averaging.apply(grid, column);
  averaging.apply(grid, column_diffused, 0.25, ks::Vec<2>::Zero(), [](double) { return 1e-6; });
  CHECK(volume(column_diffused) == Approx(volume(column)).epsilon(1e-15));
  CHECK(energy(column_diffused) < energy(column));
}

TEST_CASE("the cell-to-cell J diffusion damps a checkerboard by 1 - 2 theta a step per neighbour cell",
          "[cell_J]") {
  const ks::Grid<2> grid(h, ks::IVec<2>(10, 10));
  ks::CellAveragedJ<2> averaging(grid);
  const double amplitude = 1e-4, theta = 0.05;
  const auto sign = [](int cx, int cy) { return (cx + cy) % 2 == 0 ? 1.0 : -1.0; };
  ks::Particles<2> particles =
      block(8, 8, [&](int cx, int cy, int) { return 1.0 + amplitude * sign(cx, cy); });
  averaging.apply(grid, particles, theta, ks::Vec<2>::Zero(), [](double) { return 1e-6; });
  for (std::size_t p = 0; p < particles.size(); ++p) {
    const int cx = cell_x(particles, p), cy = cell_y(particles, p);
    // Each face with a neighbour moves 2 amplitude theta; the block's edges (a free surface) have none.
    const int neighbours = (cx > 0) + (cx < 7) + (cy > 0) + (cy < 7);
    const double factor = 1.0 - 2.0 * theta * neighbours;
    CHECK(particles.J[p] - 1.0 == Approx(amplitude * sign(cx, cy) * factor).epsilon(1e-9));
  }
  // Without diffusion the cell values are kept as they are.
  ks::Particles<2> plain = block(8, 8, [&](int cx, int cy, int) { return 1.0 + amplitude * sign(cx, cy); });
  averaging.apply(grid, plain);
  for (std::size_t p = 0; p < plain.size(); ++p)
    CHECK(plain.J[p] == Approx(1.0 + amplitude * sign(cell_x(plain, p), cell_y(plain, p))).epsilon(1e-15));
}
