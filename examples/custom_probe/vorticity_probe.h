#pragma once
// A probe written outside kickscope's tree: the fluid's vorticity extremes. In 2D the vorticity of the
// flow at a particle is omega = dv_y/dx - dv_x/dy = L(1,0) - L(0,1), L its velocity gradient. At the end
// of every step the probe gives the least and the largest omega over the particles (series.csv columns
// vorticity.min and vorticity.max, 1/s) and an event when |omega| passes `threshold`, once per excursion
// (ks::Alarm). It only reads the simulation, as every probe must.
#include <cmath>
#include <limits>

#include "probes/probe.h"

class VorticityProbe final : public ks::Probe<2> {
 public:
  explicit VorticityProbe(double threshold) : threshold_(threshold) {}

  const char* name() const override { return "vorticity"; }
  // L is kept by viscous fluids anyway; this asks the engine for it whatever the material.
  ks::ObservedFields needs() const override { return {.velocity_gradient = true}; }
  bool watches(ks::StepPoint point) const override { return point == ks::StepPoint::end_of_step; }

  void observe(ks::StepPoint point, const ks::Simulation<2>& sim, ks::EventLog& log) override {
    const std::vector<ks::Mat<2>>& L = sim.velocity_gradient();
    min_ = std::numeric_limits<double>::infinity(), max_ = -min_;
    std::size_t strongest = 0;
    for (std::size_t p = 0; p < L.size(); ++p) {
      const double omega = L[p](1, 0) - L[p](0, 1);
      if (std::abs(omega) > std::abs(L[strongest](1, 0) - L[strongest](0, 1))) strongest = p;
      min_ = std::min(min_, omega), max_ = std::max(max_, omega);
    }
    const double peak = std::max(-min_, max_);
    if (!alarm_.crossed(peak, threshold_, sim.clock().step)) return;
    ks::Event event = ks::event_at(point, sim, name(), "max_abs");
    event.value = peak;
    event.threshold = threshold_;
    event.severity = peak / threshold_;
    event.where = ks::particle_where(sim, sim.particles().id[strongest]);
    event.message = fmt::format("vorticity {:.4g} 1/s at particle {} (threshold {:.4g} 1/s)", peak,
                                sim.particles().id[strongest], threshold_);
    log.emit(std::move(event));
  }

  std::vector<std::string> columns() const override { return {"min", "max"}; }
  void append_values(std::vector<double>& row) const override { row.insert(row.end(), {min_, max_}); }

  // What a checkpoint keeps, so that a resumed run's probe goes on as if never stopped.
  nlohmann::json save() const override { return {{"alarm", alarm_.save()}}; }
  void load(const nlohmann::json& memory) override { alarm_.load(memory["alarm"]); }

 private:
  double threshold_;
  double min_ = std::numeric_limits<double>::quiet_NaN(), max_ = min_;  // nan until the first step
  ks::Alarm alarm_;
};
