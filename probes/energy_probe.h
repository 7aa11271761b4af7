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

#include "probes/grid_scan.h"
#include "probes/probe.h"

namespace ks {

template <int Dim>
class EnergyProbe final : public Probe<Dim> {
 public:
  // `grid` is the probe set's pass over the nodes, updated at after_grid_update before this probe looks.
  EnergyProbe(const ProbesSpec::Energy& spec, const Simulation<Dim>& sim, const GridScan<Dim>& grid)
      : spec_(spec), grid_(grid), initial_(sim.measures().total_energy()), scale_(std::abs(initial_)) {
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
      residual_transfers_ += grid_.totals().kinetic - sim.measures().kinetic_energy;
      updated_grid_kinetic_ = grid_.totals().updated_kinetic;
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
  // Keeps the window's minimum at the front: a deque of increasing values (amortised O(1) per step).
  void record(std::int64_t step, double value) {
    while (!window_.empty() && window_.back().second >= value) window_.pop_back();
    window_.emplace_back(step, value);
    while (window_.front().first <= step - spec_.window_steps) window_.pop_front();
  }

  ProbesSpec::Energy spec_;
  const GridScan<Dim>& grid_;
  double initial_, scale_;
  double residual_ = 0.0, rise_ = 0.0;
  double residual_transfers_ = 0.0;
  std::optional<double> updated_grid_kinetic_;       // K_grid(v^{n+1}) of the step in progress
  std::deque<std::pair<std::int64_t, double>> window_;
  Alarm alarm_;
};

}  // namespace ks
