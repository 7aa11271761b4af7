#pragma once
// Energy: kinetic, gravitational and stored (EOS) energy and the viscous dissipation (series.csv has them
// from the engine); this probe adds the budget residual E(t) + D(t) - E(0) and the rise of E + D above
// its lowest value in the last `window_steps` steps, as a fraction of |E(0)|. With fixed frictionless
// walls E + D can only fall (PIC damping, unresolved dissipation); a rise is energy from nowhere.
// The residual is split by where it arises, cumulatively (the two parts sum to it):
//   residual_transfers  the kinetic energy the transfers lose, summed over steps: K_grid - K_particles at P2G
//                       plus K_particles - K_grid(v^{n+1}) at G2P (K_grid = sum 1/2 m_i |v_i|^2 over the
//                       domain, K_particles = sum 1/2 m_p |v_p|^2; PIC loses at both, APIC and FLIP in the
//                       round trip; the APIC particles' affine motion is not in K_particles, so the two
//                       halves alone mean little there),
//   residual_rest       the rest: the grid's work against the change of gravitational and stored energy and
//                       the dissipation (a consistent force update makes it ~0), and any correction of the
//                       state (cell_J, the packing shift).
// Event: the rise passes `rise_fraction`.
#include <deque>
#include <optional>
#include <utility>

#include "probes/probe.h"

namespace ks {

template <int Dim>
class EnergyProbe final : public Probe<Dim> {
 public:
  EnergyProbe(const ProbesSpec::Energy& spec, const Simulation<Dim>& sim)
      : spec_(spec), initial_(sim.measures().total_energy()), scale_(std::abs(initial_)) {
    record(sim.clock().step, initial_);
  }

  const char* name() const override { return "energy"; }
  bool watches(StepPoint stage) const override {
    return stage == StepPoint::end_of_step || stage == StepPoint::after_grid_update;
  }
  std::vector<std::string> columns() const override {
    return {"budget_residual", "window_rise", "residual_transfers", "residual_rest"};
  }
  void append_values(std::vector<double>& row) const override {
    row.push_back(residual_);
    row.push_back(rise_);
    row.push_back(residual_transfers_);
    row.push_back(residual_ - residual_transfers_);
  }
  // The last rise, a fraction of |E(0)| (the kick detector reads it).
  double rise() const { return rise_; }
  double rise_threshold() const { return spec_.rise_fraction; }
  double residual_transfers() const { return residual_transfers_; }

  void observe(StepPoint stage, const Simulation<Dim>& sim, EventLog& log) override {
    if (stage == StepPoint::after_grid_update) {  // the measures are still the start of the step's
      const auto [grid_kinetic, updated_grid_kinetic] = grid_kinetic_energies(sim);
      residual_transfers_ += grid_kinetic - sim.measures().kinetic_energy;
      updated_grid_kinetic_ = updated_grid_kinetic;
      return;
    }
    if (updated_grid_kinetic_) residual_transfers_ += sim.measures().kinetic_energy - *updated_grid_kinetic_;
    updated_grid_kinetic_.reset();
    const double budget = sim.measures().total_energy() + sim.dissipated_energy();
    residual_ = budget - initial_;
    record(sim.clock().step, budget);
    const double lowest = window_.front().second;
    rise_ = scale_ > 0.0 ? (budget - lowest) / scale_ : 0.0;
    if (alarm_.crossed(rise_, spec_.rise_fraction, sim.clock().step)) {
      Event e = event_at(stage, sim, name(), "window_rise");
      e.severity = rise_ / spec_.rise_fraction;
      e.value = rise_;
      e.threshold = spec_.rise_fraction;
      e.details = {{"E_plus_D", budget},
                   {"window_minimum", lowest},
                   {"initial_total", initial_},
                   {"kinetic", sim.measures().kinetic_energy},
                   {"stored", sim.measures().stored_energy},
                   {"window_steps", spec_.window_steps}};
      e.message =
          fmt::format("E + D rose by {:.3g} % of E(0) within {} steps", 100.0 * rise_, spec_.window_steps);
      log.emit(std::move(e));
    }
  }

  nlohmann::json save() const override {
    return {initial_, scale_, residual_, rise_, window_, alarm_.save(), residual_transfers_};
  }
  void load(const nlohmann::json& memory) override {
    initial_ = memory.at(0), scale_ = memory.at(1), residual_ = memory.at(2), rise_ = memory.at(3);
    window_ = memory.at(4).get<std::deque<std::pair<std::int64_t, double>>>();
    alarm_.load(memory.at(5));
    // Checkpoints written before the split carry no parts: all of the residual so far counts as the rest.
    residual_transfers_ = memory.size() > 6 ? memory.at(6).get<double>() : 0.0;
  }

 private:
  // sum 1/2 m_i |v_i|^2 over the nodes the particles touched this step (the others hold no mass), each
  // node by the domain's share of it: a wall node holds its own mirror image too (boundary/symmetry_planes.h:
  // its mass doubles), so half of it is the domain's, a quarter of a corner node. For v_i = p_i / m_i and
  // for v_i^{n+1}, in one pass over the nodes.
  // Rows of nodes (slabs across the last axis; in parallel on a large grid), combined in row order: the same
  // values for any thread count.
  std::pair<double, double> grid_kinetic_energies(const Simulation<Dim>& sim) {
    const Grid<Dim>& grid = sim.grid();
    const PhysicalRows<Dim> rows(sim.active_nodes(), grid.cells);
    row_sums_.assign(rows.count, {0.0, 0.0});
#pragma omp parallel for schedule(static) if (rows.worth_threads())
    for (int r = 0; r < rows.count; ++r) {
      double energy = 0.0, updated_energy = 0.0;
      const double* const mass = grid.mass.data();
      const Vec<Dim>* const velocity = grid.velocity.data();
      const Vec<Dim>* const velocity_new = grid.velocity_new.data();
      for_each_physical_x_run(rows.row(r), grid, [&](int first, const IVec<Dim>& node, int count) {
        double run_share = 1.0;  // of the run's axes but x
        for (int d = 1; d < Dim; ++d)
          if (node[d] == 0 || node[d] == grid.cells[d]) run_share *= 0.5;
        // The sums carried through the run in registers (through the references, every add would be a
        // store and a load), in the same order.
        double e = energy, updated_e = updated_energy;
        const int last_x = grid.cells[0];
        for (int k = 0; k < count; ++k) {
          const int x = node[0] + k, i = first + k;
          const double share = x == 0 || x == last_x ? 0.5 * run_share : run_share;
          const double half_m = 0.5 * share * mass[i];
          e += half_m * velocity[i].squaredNorm();
          updated_e += half_m * velocity_new[i].squaredNorm();
        }
        energy = e, updated_energy = updated_e;
      });
      row_sums_[r] = {energy, updated_energy};
    }
    std::pair<double, double> energies{0.0, 0.0};
    for (const auto& [row, updated_row] : row_sums_) energies.first += row, energies.second += updated_row;
    return energies;
  }

  // Keeps the window's minimum at the front: a deque of increasing values (amortised O(1) per step).
  void record(std::int64_t step, double value) {
    while (!window_.empty() && window_.back().second >= value) window_.pop_back();
    window_.emplace_back(step, value);
    while (window_.front().first <= step - spec_.window_steps) window_.pop_front();
  }

  ProbesSpec::Energy spec_;
  double initial_, scale_;
  double residual_ = 0.0, rise_ = 0.0;
  double residual_transfers_ = 0.0;
  std::optional<double> updated_grid_kinetic_;       // K_grid(v^{n+1}) of the step in progress
  std::vector<std::pair<double, double>> row_sums_;  // grid_kinetic_energies', kept between calls
  std::deque<std::pair<std::int64_t, double>> window_;
  Alarm alarm_;
};

}  // namespace ks
