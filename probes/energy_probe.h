#pragma once
// Energy: kinetic, gravitational and stored (EOS) energy and the viscous dissipation (series.csv has them
// from the engine); this probe adds the budget residual E(t) + D(t) - E(0) and the rise of E + D above
// its lowest value in the last `window_steps` steps, as a fraction of |E(0)|. With fixed frictionless
// walls E + D can only fall (PIC damping, unresolved dissipation); a rise is energy from nowhere.
// Event: the rise passes `rise_fraction`.
#include <deque>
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
  bool watches(Stage stage) const override { return stage == Stage::end_of_step; }
  std::vector<std::string> columns() const override { return {"budget_residual", "window_rise"}; }
  void append_values(std::vector<double>& row) const override {
    row.push_back(residual_);
    row.push_back(rise_);
  }
  // The last rise, a fraction of |E(0)| (the kick detector reads it).
  double rise() const { return rise_; }
  double rise_threshold() const { return spec_.rise_fraction; }

  void observe(Stage stage, const Simulation<Dim>& sim, EventLog& log) override {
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
    return {initial_, scale_, residual_, rise_, window_, alarm_.save()};
  }
  void load(const nlohmann::json& memory) override {
    initial_ = memory[0], scale_ = memory[1], residual_ = memory[2], rise_ = memory[3];
    window_ = memory[4].get<std::deque<std::pair<std::int64_t, double>>>();
    alarm_.load(memory[5]);
  }

 private:
  // Keeps the window's minimum at the front: a deque of increasing values (amortised O(1) per step).
  void record(std::int64_t step, double value) {
    while (!window_.empty() && window_.back().second >= value) window_.pop_back();
    window_.emplace_back(step, value);
    while (window_.front().first <= step - spec_.window_steps) window_.pop_front();
  }

  ProbesSpec::Energy spec_;
  double initial_, scale_;
  double residual_ = 0.0, rise_ = 0.0;
  std::deque<std::pair<std::int64_t, double>> window_;
  Alarm alarm_;
};

}  // namespace ks
