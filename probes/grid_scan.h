#pragma once
// One pass over the grid per step, after the grid update, shared by the probes that read the nodes (a probe
// set costs one pass over the nodes, not one per probe). Over the physical nodes of the box the particles
// touched this step (the others hold no mass), it gives
//   the kinetic energies  sum 1/2 m_i |v_i|^2 for v_i = p_i / m_i and for v_i^{n+1}, each node by the
//                         domain's share of it: a wall node holds its own mirror image too
//                         (boundary/symmetry_planes.h: its mass doubles), so half of it is the domain's, a
//                         quarter of a corner node (the energy probe);
//   the light nodes       nodes lighter than a fraction of a full cell's mass (rho0 h^d) that carry force: how
//                         many, the lightest, and the largest acceleration f_i / m_i actually applied to one,
//                         with the node that has it (the engine skips nodes below min_acceleration_mass; the
//                         small-mass probe).
// Rows of nodes (slabs across the last axis; in parallel on a large grid), combined in row order: the same
// values for any thread count.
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
    IVec<Dim> worst = IVec<Dim>::Zero();  // the node of max_acceleration (the first, in row order)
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
    const PhysicalRows<Dim> rows(sim.active_nodes(), grid.cells);
    rows_.assign(rows.count, Totals{});
#pragma omp parallel for schedule(static) if (rows.worth_threads())
    for (int r = 0; r < rows.count; ++r) {
      const double* const mass = grid.mass.data();
      const Vec<Dim>* const velocity = grid.velocity.data();
      const Vec<Dim>* const velocity_new = grid.velocity_new.data();
      const Vec<Dim>* const force = grid.force.data();
      double energy = 0.0, updated_energy = 0.0;
      LightNodes& light = rows_[r].light;
      for_each_physical_x_run(rows.row(r), grid, [&](int first, const IVec<Dim>& node, int count) {
        double run_share = 1.0;  // of the run's axes but x
        for (int d = 1; d < Dim; ++d)
          if (node[d] == 0 || node[d] == grid.cells[d]) run_share *= 0.5;
        // The sums carried through the run in registers (through the references, every add would be a
        // store and a load), in the same order.
        double e = energy, updated_e = updated_energy;
        const int last_x = grid.cells[0];
        for (int k = 0; k < count; ++k) {
          const int i = first + k;
          const double m = mass[i];
          if constexpr (Energies) {
            const int x = node[0] + k;
            const double share = x == 0 || x == last_x ? 0.5 * run_share : run_share;
            const double half_m = 0.5 * share * m;
            e += half_m * velocity[i].squaredNorm();
            updated_e += half_m * velocity_new[i].squaredNorm();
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
              light.worst[0] += k;
            }
          }
        }
        energy = e, updated_energy = updated_e;
      });
      rows_[r].kinetic = energy, rows_[r].updated_kinetic = updated_energy;
    }
    totals_ = Totals{};
    for (const Totals& row : rows_) {
      totals_.kinetic += row.kinetic, totals_.updated_kinetic += row.updated_kinetic;
      totals_.light.merge(row.light);
    }
  }

  bool energies_;
  double light_fraction_;
  std::vector<Totals> rows_;  // each row's, kept between calls
  Totals totals_;
};

}  // namespace ks
