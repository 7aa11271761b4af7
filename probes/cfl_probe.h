#pragma once
// Effective CFL: dt (c + |v|) / h with c from the current tangent modulus, whatever rule chose dt (series.csv
// has it as cfl_effective). A step chosen from sqrt(K / rho), or fixed, can pass the explicit stability
// limit without anyone noticing. Event: it passes `threshold` (1 by default, the limit itself).
#include "probes/probe.h"

namespace ks {

template <int Dim>
class CflProbe final : public Probe<Dim> {
 public:
  explicit CflProbe(const ProbesSpec::Cfl& spec) : spec_(spec) {}

  const char* name() const override { return "cfl"; }
  bool watches(StepPoint stage) const override { return stage == StepPoint::end_of_step; }
  std::vector<std::string> columns() const override { return {}; }
  void append_values(std::vector<double>&) const override {}

  void observe(StepPoint stage, const Simulation<Dim>& sim, EventLog& log) override {
    const double cfl = sim.effective_cfl();
    if (alarm_.crossed(cfl, spec_.threshold, sim.clock().step)) {
      Event e = event_at(stage, sim, name(), "cfl_effective");
      e.severity = cfl / spec_.threshold;
      e.value = cfl;
      e.threshold = spec_.threshold;
      e.details = {{"dt", sim.step_dt()}, {"max_signal_speed", sim.measures().max_signal_speed_tangent}};
      e.message = fmt::format("dt = {:.3g} s is {:.2f} x h / (c + |v|) with the tangent wave speed",
                              sim.step_dt(), cfl);
      log.emit(std::move(e));
    }
  }

  nlohmann::json save() const override { return alarm_.save(); }
  void load(const nlohmann::json& memory) override { alarm_.load(memory); }

 private:
  ProbesSpec::Cfl spec_;
  Alarm alarm_;
};

}  // namespace ks
