#pragma once
// Pressure noise, every `interval` steps: the checkerboard index and the hydrostatic error of
// analysis/pressure_noise.h. The values hold between evaluations (NaN before the first). Event: the
// checkerboard index passes `checkerboard_threshold`.
#include <limits>

#include "analysis/pressure_noise.h"
#include "probes/probe.h"

namespace ks {

template <int Dim>
class PressureNoiseProbe final : public Probe<Dim> {
 public:
  PressureNoiseProbe(const ProbesSpec::PressureNoise& spec, const SceneScales& scales, const Scene& scene)
      : spec_(spec), scales_(scales), measure_(scene, scales) {}

  const char* name() const override { return "pressure_noise"; }
  bool watches(Stage stage) const override { return stage == Stage::end_of_step; }
  std::vector<std::string> columns() const override { return {"checkerboard_index", "hydrostatic_error"}; }
  void append_values(std::vector<double>& row) const override {
    row.push_back(checkerboard_);
    row.push_back(hydrostatic_error_);
  }

  void observe(Stage stage, const Simulation<Dim>& sim, EventLog& log) override {
    // A blown-up state may have particles off the grid; the run ends at this step anyway.
    if (sim.clock().step % spec_.interval != 0 || !sim.measures().blow_up_reason.empty()) return;
    const PressureNoiseValues values = measure_.measure(sim);
    checkerboard_ = values.checkerboard_index;
    hydrostatic_error_ = values.hydrostatic_error;
    if (alarm_.crossed(checkerboard_, spec_.checkerboard_threshold, sim.clock().step)) {
      Event e = event_at(stage, sim, name(), "checkerboard_index");
      e.severity = checkerboard_ / spec_.checkerboard_threshold;
      e.value = checkerboard_;
      e.threshold = spec_.checkerboard_threshold;
      e.details = {{"hydrostatic_error", hydrostatic_error_}, {"rho0_g_H", scales_.hydrostatic_scale}};
      e.message =
          fmt::format("pressure checkerboard index {:.3g} (RMS of P - P~ over rho0 g H)", checkerboard_);
      log.emit(std::move(e));
    }
  }

  nlohmann::json save() const override { return {checkerboard_, hydrostatic_error_, alarm_.save()}; }
  void load(const nlohmann::json& memory) override {
    checkerboard_ = memory[0].is_null() ? std::numeric_limits<double>::quiet_NaN() : memory[0].get<double>();
    hydrostatic_error_ =
        memory[1].is_null() ? std::numeric_limits<double>::quiet_NaN() : memory[1].get<double>();
    alarm_.load(memory[2]);
  }

 private:
  ProbesSpec::PressureNoise spec_;
  SceneScales scales_;
  PressureNoise<Dim> measure_;
  double checkerboard_ = std::numeric_limits<double>::quiet_NaN();
  double hydrostatic_error_ = std::numeric_limits<double>::quiet_NaN();
  Alarm alarm_;
};

}  // namespace ks
