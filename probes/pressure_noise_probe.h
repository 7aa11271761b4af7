#pragma once
// Pressure noise, every `interval` steps: the checkerboard index, the hydrostatic error and the packing
// over-fill of analysis/pressure_noise.h. The values hold between evaluations (NaN before the first). Event:
// the checkerboard index passes `checkerboard_threshold`.
#include <limits>

#include "engine/analysis/pressure_noise.h"
#include "probes/probe.h"

namespace ks {

template <int Dim>
class PressureNoiseProbe final : public Probe<Dim> {
 public:
  PressureNoiseProbe(const ProbesSpec::PressureNoise& spec, const SceneScales& scales, const Scene& scene)
      : spec_(spec), scales_(scales), measure_(scene, scales) {}

  const char* name() const override { return "pressure_noise"; }
  bool watches(StepPoint stage) const override { return stage == StepPoint::end_of_step; }
  std::vector<std::string> columns() const override {
    return {"checkerboard_index", "hydrostatic_error", "packing_overfill"};
  }
  void append_values(std::vector<double>& row) const override {
    row.push_back(checkerboard_);
    row.push_back(hydrostatic_error_);
    row.push_back(packing_overfill_);
  }

  void observe(StepPoint stage, const Simulation<Dim>& sim, EventLog& log) override {
    // A blown-up state may have particles off the grid; the run ends at this step anyway.
    if (sim.clock().step % spec_.interval != 0 || !sim.measures().blow_up_reason.empty()) return;
    const PressureNoiseValues values = measure_.measure(sim);
    checkerboard_ = values.checkerboard_index;
    hydrostatic_error_ = values.hydrostatic_error;
    packing_overfill_ = values.packing_overfill;
    if (alarm_.crossed(checkerboard_, spec_.checkerboard_threshold, sim.clock().step)) {
      Event e = event_at(stage, sim, name(), "checkerboard_index");
      e.severity = checkerboard_ / spec_.checkerboard_threshold;
      e.value = checkerboard_;
      e.threshold = spec_.checkerboard_threshold;
      e.details = {{"hydrostatic_error", hydrostatic_error_},
                   {"packing_overfill", packing_overfill_},
                   {"rho0_g_H", scales_.hydrostatic_scale}};
      e.message =
          fmt::format("pressure checkerboard index {:.3g} (RMS of P - P~ over rho0 g H)", checkerboard_);
      log.emit(std::move(e));
    }
  }

  nlohmann::json save() const override {
    return {checkerboard_, hydrostatic_error_, packing_overfill_, alarm_.save()};
  }
  void load(const nlohmann::json& memory) override {
    auto value = [](const nlohmann::json& v) {
      return v.is_null() ? std::numeric_limits<double>::quiet_NaN() : v.get<double>();
    };
    // Checkpoints written before the packing over-fill existed hold three entries.
    const bool has_overfill = memory.size() == 4;
    checkerboard_ = value(memory.at(0));
    hydrostatic_error_ = value(memory.at(1));
    packing_overfill_ = has_overfill ? value(memory.at(2)) : std::numeric_limits<double>::quiet_NaN();
    alarm_.load(memory.at(has_overfill ? 3 : 2));
  }

 private:
  ProbesSpec::PressureNoise spec_;
  SceneScales scales_;
  PressureNoise<Dim> measure_;
  double checkerboard_ = std::numeric_limits<double>::quiet_NaN();
  double hydrostatic_error_ = std::numeric_limits<double>::quiet_NaN();
  double packing_overfill_ = std::numeric_limits<double>::quiet_NaN();
  Alarm alarm_;
};

}  // namespace ks
