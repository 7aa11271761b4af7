#pragma once
// Integrity: particles with a non-finite position, velocity or J, and particles outside the domain. Either
// makes the state unusable (the run ends as blew-up, whatever the policy); the event says how many and
// names the first. Always on.
#include "probes/particle_scan.h"
#include "probes/probe.h"

namespace ks {

template <int Dim>
class IntegrityProbe final : public Probe<Dim> {
 public:
  explicit IntegrityProbe(const ParticleScan<Dim>& scan) : scan_(scan) {}

  const char* name() const override { return "integrity"; }
  bool watches(StepPoint stage) const override { return stage == StepPoint::end_of_step; }
  std::vector<std::string> columns() const override { return {"non_finite", "outside_domain"}; }
  void append_values(std::vector<double>& row) const override {
    row.push_back(scan_.totals.non_finite);
    row.push_back(scan_.totals.outside_domain);
  }

  void observe(StepPoint stage, const Simulation<Dim>& sim, EventLog& log) override {
    const int non_finite = scan_.totals.non_finite, outside = scan_.totals.outside_domain;
    if (non_finite + outside == 0 || reported_) return;
    reported_ = true;
    Event e = event_at(stage, sim, name(), non_finite > 0 ? "non_finite" : "outside_domain");
    e.level = "fatal";
    e.value = non_finite + outside;
    e.threshold = 0.0;
    e.severity = e.value;
    const std::int64_t id = sim.measures().blow_up_particle_id;
    if (id >= 0) e.where = particle_where(sim, static_cast<std::uint32_t>(id));
    e.details = {{"non_finite", non_finite}, {"outside_domain", outside}};
    e.message = fmt::format("{} non-finite particle(s), {} outside the domain", non_finite, outside);
    log.emit(std::move(e));
  }

  nlohmann::json save() const override { return reported_; }
  void load(const nlohmann::json& memory) override { reported_ = memory.get<bool>(); }

 private:
  const ParticleScan<Dim>& scan_;
  bool reported_ = false;
};

}  // namespace ks
