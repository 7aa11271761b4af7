#pragma once
// J = V / V0: the smallest and largest (series.csv has them from the engine), and how many particles
// have J <= 0 (an inverted particle: the linear update J <- J (1 + dt tr L) lets it show) or J outside
// [min, max] (a compression or expansion no water at these pressures has). Events: particles out of
// bounds (warning), particles with J <= 0 (fatal).
#include "probes/particle_scan.h"
#include "probes/probe.h"

namespace ks {

template <int Dim>
class JacobianProbe final : public Probe<Dim> {
 public:
  JacobianProbe(const ProbesSpec::JBounds& spec, const ParticleScan<Dim>& scan) : spec_(spec), scan_(scan) {}

  const char* name() const override { return "J"; }
  bool watches(StepPoint stage) const override { return stage == StepPoint::end_of_step; }
  std::vector<std::string> columns() const override { return {"nonpositive", "out_of_bounds"}; }
  void append_values(std::vector<double>& row) const override {
    row.push_back(scan_.totals.J_nonpositive);
    row.push_back(scan_.totals.J_out_of_bounds);
  }

  void observe(StepPoint stage, const Simulation<Dim>& sim, EventLog& log) override {
    const ScanTotals& t = scan_.totals;
    const std::int64_t step = sim.clock().step;
    if (bounds_alarm_.crossed(t.J_out_of_bounds, 0.5, step, 1.0))
      emit(stage, sim, log, "out_of_bounds", "warning", t.J_out_of_bounds);
    if (inversion_alarm_.crossed(t.J_nonpositive, 0.5, step, 1.0))
      emit(stage, sim, log, "nonpositive", "fatal", t.J_nonpositive);
  }

  nlohmann::json save() const override { return {bounds_alarm_.save(), inversion_alarm_.save()}; }
  void load(const nlohmann::json& memory) override {
    bounds_alarm_.load(memory.at(0)), inversion_alarm_.load(memory.at(1));
  }

 private:
  void emit(StepPoint stage, const Simulation<Dim>& sim, EventLog& log, const char* signal, const char* level,
            int count) {
    const std::size_t worst = static_cast<std::size_t>(scan_.totals.J_excess.index);
    const double J = sim.particles().J[worst];
    Event e = event_at(stage, sim, name(), signal);
    e.level = level;
    e.value = J;
    e.threshold = J <= 0.0 ? 0.0 : (J < spec_.min ? spec_.min : spec_.max);
    e.severity = J > 0.0 ? std::max(spec_.min / J, J / spec_.max) : 1e300;  // JSON has no infinity
    e.where = particle_where(sim, sim.particles().id[worst]);
    e.details = {{"particles", count}, {"bounds", {spec_.min, spec_.max}}};
    e.message = fmt::format("{} particle(s) with J {}; worst J = {:.4g}", count,
                            J <= 0.0 ? "<= 0" : fmt::format("outside [{}, {}]", spec_.min, spec_.max), J);
    log.emit(std::move(e));
  }

  ProbesSpec::JBounds spec_;
  const ParticleScan<Dim>& scan_;
  Alarm bounds_alarm_, inversion_alarm_;
};

}  // namespace ks
