#pragma once
// The column-weight hydrostatic reference of docs/physics.md, free of the EOS: the pressure on a particle is
// g times the mass per unit area above it, in vertical columns one cell wide (area h^(d-1)):
//   P_hyd(p) = |g| sum_q m_q H(y_q - y_p) / h^(d-1),
// with H a unit step smoothed linearly over one particle layer (thickness `layer`, h / ppc): a particle
// counts half of its own mass, as the reference form has it, and so do the particles of its own layer. With
// the sharp step, two particles side by side in a column would be counted one above the other and the
// reference itself would be off by +-m g / (2 h^(d-1)), rho0 g h / 8 for 2 x 2 particles per cell.
// Exact for fluid at rest in layers; the vertical axis is the last one.
//
// In motion the same balance holds for the fluid above the particle with each mass weighing
// m_q (|g| + a_q) instead of m_q |g|, a_q its upward acceleration (side tractions of an inviscid fluid
// are horizontal): `vertical_load` gives |g| + a_q per particle, the dynamic column weight that a slosh
// leaves exact.
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "engine/core/fast_floor.h"
#include "engine/executor/parallel_region.h"
#include "engine/state/particles.h"

namespace ks {

template <int Dim>
std::vector<double> column_weight_pressure(const Particles<Dim>& particles, double cell_size, double layer,
                                           const std::vector<double>& vertical_load) {
  const std::size_t n = particles.size();
  // Columns by their horizontal cell indices, numbered over the box the particles span; a stable
  // counting sort puts each column's particles together, in array order (deterministic).
  std::vector<int> column(n);
  IVec<Dim> lo = IVec<Dim>::Constant(std::numeric_limits<int>::max()), hi = -lo;
  for (std::size_t p = 0; p < n; ++p)
    for (int d = 0; d + 1 < Dim; ++d) {
      const int c = fast_floor(particles.position[p][d] / cell_size);
      lo[d] = std::min(lo[d], c), hi[d] = std::max(hi[d], c);
    }
  std::size_t columns = 1;
  for (int d = 0; d + 1 < Dim; ++d) columns *= static_cast<std::size_t>(n > 0 ? hi[d] - lo[d] + 1 : 0);
  std::vector<std::size_t> start(columns + 1, 0);
  for (std::size_t p = 0; p < n; ++p) {
    std::size_t index = 0, stride = 1;
    for (int d = 0; d + 1 < Dim; ++d) {
      index += (fast_floor(particles.position[p][d] / cell_size) - lo[d]) * stride;
      stride *= hi[d] - lo[d] + 1;
    }
    column[p] = static_cast<int>(index);
    ++start[index + 1];
  }
  for (std::size_t c = 0; c < columns; ++c) start[c + 1] += start[c];
  std::vector<std::size_t> members(n), fill(start.begin(), start.end() - 1);
  for (std::size_t p = 0; p < n; ++p) members[fill[column[p]]++] = p;

  const double area = std::pow(cell_size, Dim - 1);
  auto height = [&](std::size_t p) { return particles.position[p][Dim - 1]; };
  std::vector<double> pressure(n, 0.0);
  // Columns are independent: each writes only its own particles' pressures.
  parallel_region([&] {
#pragma omp for schedule(dynamic, 4)
    for (std::ptrdiff_t c = 0; c < static_cast<std::ptrdiff_t>(columns); ++c) {
      const auto first = members.begin() + start[c], last = members.begin() + start[c + 1];
      std::stable_sort(first, last, [&](std::size_t a, std::size_t b) { return height(a) > height(b); });
      const std::size_t count = static_cast<std::size_t>(last - first);
      // weight_above[k]: the weight of the column's first k particles, all at least as high as the k-th.
      std::vector<double> weight_above(count + 1, 0.0);
      for (std::size_t k = 0; k < count; ++k)
        weight_above[k + 1] = weight_above[k] + particles.mass[first[k]] * vertical_load[first[k]];
      std::size_t top = 0, bottom = 0;  // the window of members within half a layer of y_p
      for (std::size_t k = 0; k < count; ++k) {
        const double y = height(first[k]);
        while (height(first[top]) >= y + 0.5 * layer) ++top;
        while (bottom < count && height(first[bottom]) > y - 0.5 * layer) ++bottom;
        double weight = weight_above[top];
        for (std::size_t q = top; q < bottom; ++q)
          weight +=
              particles.mass[first[q]] * vertical_load[first[q]] * (0.5 + (height(first[q]) - y) / layer);
        pressure[first[k]] = weight / area;
      }
    }
  });
  return pressure;
}

// The static column weight: every particle weighs m |g|.
template <int Dim>
std::vector<double> column_weight_pressure(const Particles<Dim>& particles, double cell_size, double layer,
                                           double gravity) {
  return column_weight_pressure(particles, cell_size, layer, std::vector<double>(particles.size(), gravity));
}

}  // namespace ks
