#pragma once
// Speed and acceleration: the largest particle speed against the free-fall bound sqrt(2 g H) of the scene
// (H: the top of the highest body above the floor; a falling column gives no particle more, though a
// jet running up a wall can briefly reach about twice that), and the largest particle acceleration
// |v^{n+1} - v^n| / dt in units of g. Events: the speed ratio passes `speed_factor`; the acceleration
// passes `acceleration_g`.
#include "probes/particle_scan.h"
#include "probes/probe.h"

namespace ks {

template <int Dim>
class MotionProbe final : public Probe<Dim> {
 public:
  MotionProbe(const ProbesSpec::Motion& spec, const SceneScales& scales, const ParticleScan<Dim>& scan)
      : spec_(spec), scales_(scales), scan_(scan) {}

  const char* name() const override { return "motion"; }
  bool watches(StepPoint stage) const override { return stage == StepPoint::end_of_step; }
  std::vector<std::string> columns() const override { return {"speed_ratio", "max_acceleration_g"}; }
  void append_values(std::vector<double>& row) const override {
    row.push_back(speed_ratio_);
    row.push_back(max_acceleration_g_);
  }

  void observe(StepPoint stage, const Simulation<Dim>& sim, EventLog& log) override {
    const double speed = scan_.totals.speed.value;
    speed_ratio_ = scales_.free_fall_speed > 0.0 ? speed / scales_.free_fall_speed : 0.0;
    max_acceleration_g_ = scan_.totals.acceleration.value / scales_.g;
    const std::int64_t step = sim.clock().step;
    if (speed_alarm_.crossed(speed_ratio_, spec_.speed_factor, step)) {
      const std::vector<Vec<Dim>>& v = sim.particles().velocity;
      const auto fastest = std::max_element(v.begin(), v.end(), [](const Vec<Dim>& a, const Vec<Dim>& b) {
        return a.squaredNorm() < b.squaredNorm();
      });
      const std::uint32_t id = sim.particles().id[fastest - v.begin()];
      Event e = event_at(stage, sim, name(), "speed_ratio");
      e.severity = speed_ratio_ / spec_.speed_factor;
      e.value = speed_ratio_;
      e.threshold = spec_.speed_factor;
      e.where = particle_where(sim, id);
      e.details = {{"speed", speed}, {"free_fall_speed", scales_.free_fall_speed}};
      e.message = fmt::format("particle {} moves at {:.3g} m/s, {:.2f} x the free-fall speed sqrt(2 g H)", id,
                              speed, speed_ratio_);
      log.emit(std::move(e));
    }
    if (acceleration_alarm_.crossed(max_acceleration_g_, spec_.acceleration_g, step)) {
      const std::uint32_t id = sim.particles().id[scan_.totals.acceleration.index];
      Event e = event_at(stage, sim, name(), "max_acceleration_g");
      e.severity = max_acceleration_g_ / spec_.acceleration_g;
      e.value = max_acceleration_g_;
      e.threshold = spec_.acceleration_g;
      e.where = particle_where(sim, id);
      e.message = fmt::format("particle {} accelerated at {:.3g} g", id, max_acceleration_g_);
      log.emit(std::move(e));
    }
  }

  nlohmann::json save() const override {
    return {speed_ratio_, max_acceleration_g_, speed_alarm_.save(), acceleration_alarm_.save()};
  }
  void load(const nlohmann::json& memory) override {
    speed_ratio_ = memory.at(0), max_acceleration_g_ = memory.at(1), speed_alarm_.load(memory.at(2)),
    acceleration_alarm_.load(memory.at(3));
  }

 private:
  ProbesSpec::Motion spec_;
  SceneScales scales_;
  const ParticleScan<Dim>& scan_;
  double speed_ratio_ = 0.0, max_acceleration_g_ = 0.0;
  Alarm speed_alarm_, acceleration_alarm_;
};

}  // namespace ks
