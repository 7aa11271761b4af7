#pragma once
// F condition number: the largest and the 99th-percentile cond(F) over the particles, on the particle
// scan's history steps (every 10), held between. Asking for it makes the engine track F also for fluids (F <-
// (I + dt L) F beside J), so it measures how much a region has been sheared since the start, whatever the
// scheme keeps. Event: the largest passes `threshold`.
#include "probes/particle_scan.h"
#include "probes/probe.h"

namespace ks {

template <int Dim>
class FConditionProbe final : public Probe<Dim> {
 public:
  FConditionProbe(const ProbesSpec::FCondition& spec, const ParticleScan<Dim>& scan)
      : spec_(spec), scan_(scan) {}

  const char* name() const override { return "f_condition"; }
  ObservedFields needs() const override { return {.deformation_gradient = true}; }
  bool watches(StepPoint stage) const override { return stage == StepPoint::end_of_step; }
  std::vector<std::string> columns() const override { return {"max", "p99"}; }
  void append_values(std::vector<double>& row) const override {
    row.push_back(max_);
    row.push_back(p99_);
  }

  void observe(StepPoint stage, const Simulation<Dim>& sim, EventLog& log) override {
    if (!scan_.history_step(sim.clock().step)) return;
    max_ = scan_.totals.condition.value;
    sorted_.assign(scan_.condition.begin(), scan_.condition.end());
    const std::size_t rank = (sorted_.size() - 1) * 99 / 100;
    std::nth_element(sorted_.begin(), sorted_.begin() + rank, sorted_.end());
    p99_ = sorted_[rank];
    if (alarm_.crossed(max_, spec_.threshold, sim.clock().step)) {
      const std::uint32_t id = sim.particles().id[scan_.totals.condition.index];
      Event e = event_at(stage, sim, name(), "max");
      e.severity = max_ / spec_.threshold;
      e.value = max_;
      e.threshold = spec_.threshold;
      e.where = particle_where(sim, id);
      e.details = {{"p99", p99_}};
      e.message = fmt::format("cond(F) of particle {} reached {:.3g}", id, max_);
      log.emit(std::move(e));
    }
  }

  nlohmann::json save() const override { return {max_, p99_, alarm_.save()}; }
  void load(const nlohmann::json& memory) override {
    max_ = memory.at(0), p99_ = memory.at(1), alarm_.load(memory.at(2));
  }

 private:
  ProbesSpec::FCondition spec_;
  const ParticleScan<Dim>& scan_;
  std::vector<float> sorted_;
  double max_ = 1.0, p99_ = 1.0;
  Alarm alarm_;
};

}  // namespace ks
