#pragma once
// One pass over the grid per step, after the grid update, shared by the probes that read the nodes (a probe
// set costs one pass over the nodes, not one per probe). Over the physical nodes of the node tiles the
// particles touched this step (the others hold no mass), it gives
//   the kinetic energies  sum 1/2 m_i |v_i|^2 for v_i = p_i / m_i and for v_i^{n+1}, each node by the
//                         domain's share of it: a wall node holds its own mirror image too
//                         (boundary/symmetry_planes.h: its mass doubles), so half of it is the domain's, a
//                         quarter of a corner node (the energy probe);
//   the light nodes       nodes lighter than a fraction of a full cell's mass (rho0 h^d) that carry force: how
//                         many, the lightest, and the largest acceleration f_i / m_i actually applied to one,
//                         with the node that has it (the engine skips nodes below min_acceleration_mass; the
//                         small-mass probe).
// Tile by tile, each by the thread whose share of the step holds the tile's nodes in its cache, the tiles'
// sums combined in tile order: the same values for any thread count.
#include <limits>
#include <vector>

#include "probes/probe.h"

namespace ks {

template <int Dim>
class GridScan {
 public:
  struct LightNodes {
    int count = 0;
    double min_mass = std::numeric_limits<double>::infinity(), max_acceleration = 0.0, worst_mass = 0.0;
    // The node of max_acceleration: the first, the tiles in order and each tile's nodes row by row.
    IVec<Dim> worst = IVec<Dim>::Zero();
    void merge(const LightNodes& other) {
      count += other.count;
      min_mass = std::min(min_mass, other.min_mass);
      if (other.max_acceleration > max_acceleration)
        max_acceleration = other.max_acceleration, worst = other.worst, worst_mass = other.worst_mass;
    }
  };
  struct Totals {
    double kinetic = 0.0, updated_kinetic = 0.0;  // J: for v_i and for v_i^{n+1}, when energies are asked
    LightNodes light;                             // when light nodes are asked
  };

  // `energies`: whether to sum the kinetic energies; `light_fraction`: nodes below this fraction of a full
  // cell's mass count as light (0: none are looked for).
  GridScan(bool energies, double light_fraction) : energies_(energies), light_fraction_(light_fraction) {}

  void update(const Simulation<Dim>& sim) {
    if (energies_ && light_fraction_ > 0.0)
      scan<true, true>(sim);
    else if (energies_)
      scan<true, false>(sim);
    else
      scan<false, true>(sim);
  }
  const Totals& totals() const { return totals_; }

 private:
  template <bool Energies, bool Light>
  void scan(const Simulation<Dim>& sim) {
    const Grid<Dim>& grid = sim.grid();
    const double light_mass = light_fraction_ * sim.full_cell_mass(), applied_from = sim.min_acceleration_mass();
    tiles_.assign(sim.touched_node_tiles(), Totals{});
    sim.for_each_touched_node_tile([&](std::ptrdiff_t k, const IVec<Dim>& tile_lo, const IVec<Dim>& tile_hi) {
      const double* const mass = grid.mass.data();
      const Vec<Dim>* const velocity = grid.velocity.data();
      const Vec<Dim>* const velocity_new = grid.velocity_new.data();
      const Vec<Dim>* const force = grid.force.data();
      // The tile's physical nodes [lo, hi], line by line along x.
      IVec<Dim> lo, hi;
      for (int d = 0; d < Dim; ++d)
        lo[d] = std::max(tile_lo[d], 0), hi[d] = std::min(tile_hi[d] - 1, grid.cells[d]);
      if ((hi.array() < lo.array()).any()) return;
      // The sums carried in registers (through a reference, every add would be a store and a load).
      double energy = 0.0, updated_energy = 0.0;
      LightNodes light;
      const int last_x = grid.cells[0];
      IVec<Dim> node = lo;
      while (true) {
        double line_share = 1.0;  // of the line's axes but x
        for (int d = 1; d < Dim; ++d)
          if (node[d] == 0 || node[d] == grid.cells[d]) line_share *= 0.5;
        const int first = grid.index(node);
        for (int x = lo[0]; x <= hi[0]; ++x) {
          const int i = first + (x - lo[0]);
          const double m = mass[i];
          if constexpr (Energies) {
            const double share = x == 0 || x == last_x ? 0.5 * line_share : line_share;
            const double half_m = 0.5 * share * m;
            energy += half_m * velocity[i].squaredNorm();
            updated_energy += half_m * velocity_new[i].squaredNorm();
          }
          if constexpr (Light) {
            if (!(m > 0.0 && m < light_mass)) continue;  // most nodes: full or empty
            const double f = force[i].norm();
            if (f == 0.0) continue;
            ++light.count;
            light.min_mass = std::min(light.min_mass, m);
            const double a = m >= applied_from ? f / m : 0.0;
            if (a > light.max_acceleration) {
              light.max_acceleration = a, light.worst = node, light.worst_mass = m;
              light.worst[0] = x;
            }
          }
        }
        int d = 1;
        while (d < Dim && ++node[d] > hi[d]) node[d] = lo[d], ++d;
        if (d == Dim) break;
      }
      tiles_[k] = {energy, updated_energy, light};
    });
    totals_ = Totals{};
    for (const Totals& tile : tiles_) {
      totals_.kinetic += tile.kinetic, totals_.updated_kinetic += tile.updated_kinetic;
      totals_.light.merge(tile.light);
    }
  }

  bool energies_;
  double light_fraction_;
  std::vector<Totals> tiles_;  // each touched node tile's, kept between calls
  Totals totals_;
};

}  // namespace ks
