#pragma once
// The implicit integrator's pressure solve (engine/stages/pressure_solve.h): an event when it does not
// converge (level fatal: the run ends there with status failed; series.csv has every step's iterations,
// residual and divergence).
#include "probes/probe.h"

namespace ks {

template <int Dim>
class PressureSolveProbe final : public Probe<Dim> {
 public:
  const char* name() const override { return "pressure_solve"; }
  bool watches(StepPoint stage) const override { return stage == StepPoint::after_grid_update; }
  std::vector<std::string> columns() const override { return {}; }
  void append_values(std::vector<double>&) const override {}

  void observe(StepPoint stage, const Simulation<Dim>& sim, EventLog& log) override {
    const PressureSolveStatus& status = sim.model().pressure_fields->status;
    if (status.converged) return;
    const SolverSpec& solver = sim.scene().solver;
    Event e = event_at(stage, sim, name(), "residual");
    e.level = "fatal";
    e.value = status.residual;
    e.threshold = solver.pressure_tolerance;
    e.severity = status.residual / solver.pressure_tolerance;
    e.details = {{"iterations", status.iterations},
                 {"max_iterations", solver.pressure_max_iterations},
                 {"fluid_cells", status.unknowns}};
    e.message = sim.failure();
    log.emit(std::move(e));
  }

  nlohmann::json save() const override { return nlohmann::json::object(); }
  void load(const nlohmann::json&) override {}
};

}  // namespace ks
