// Cell-averaged J (stepper/cell_averaged_j.h): each particle takes its cell's volume-weighted mean J; the
// optional cell-to-cell diffusion damps a checkerboard of cell values at the rate of the explicit second
// difference and leaves a field linear across cells (the hydrostatic column) untouched.
#include <catch2/catch.hpp>
#include <cmath>
#include <functional>

#include "stepper/cell_averaged_j.h"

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

TEST_CASE("the cell-to-cell J diffusion leaves a field linear across cells as it is", "[cell_J]") {
  const ks::Grid<2> grid(h, ks::IVec<2>(10, 10));
  ks::CellAveragedJ<2> averaging(grid);
  // As in a column at rest: J rising linearly with depth, here along both axes, over 6 x 5 cells against
  // the walls x = 0 and y = 0 (where no direction has two neighbours to difference across).
  const auto linear = [](int cx, int cy, int) { return 1.0 + 1e-3 * (5 - cy) + 2e-4 * cx; };
  ks::Particles<2> particles = block(6, 5, linear);
  averaging.apply(grid, particles, 0.25);
  for (std::size_t p = 0; p < particles.size(); ++p)
    CHECK(particles.J[p] == Approx(linear(cell_x(particles, p), cell_y(particles, p), 0)).epsilon(1e-14));
}

TEST_CASE("the cell-to-cell J diffusion damps a checkerboard by 1 - 8 theta a step inside the fluid",
          "[cell_J]") {
  const ks::Grid<2> grid(h, ks::IVec<2>(10, 10));
  ks::CellAveragedJ<2> averaging(grid);
  const double amplitude = 1e-4, theta = 0.05;
  const auto sign = [](int cx, int cy) { return (cx + cy) % 2 == 0 ? 1.0 : -1.0; };
  ks::Particles<2> particles =
      block(8, 8, [&](int cx, int cy, int) { return 1.0 + amplitude * sign(cx, cy); });
  averaging.apply(grid, particles, theta);
  for (std::size_t p = 0; p < particles.size(); ++p) {
    const int cx = cell_x(particles, p), cy = cell_y(particles, p);
    const bool interior_x = 0 < cx && cx < 7;
    const bool interior_y = 0 < cy && cy < 7;
    // -4 amplitude sign per direction differenced; none across the block's edges (a free surface).
    const double factor = 1.0 - 4.0 * theta * (interior_x + interior_y);
    CHECK(particles.J[p] - 1.0 == Approx(amplitude * sign(cx, cy) * factor).epsilon(1e-9));
  }
  // Without diffusion the cell values are kept as they are.
  ks::Particles<2> plain = block(8, 8, [&](int cx, int cy, int) { return 1.0 + amplitude * sign(cx, cy); });
  averaging.apply(grid, plain);
  for (std::size_t p = 0; p < plain.size(); ++p)
    CHECK(plain.J[p] == Approx(1.0 + amplitude * sign(cell_x(plain, p), cell_y(plain, p))).epsilon(1e-15));
}
