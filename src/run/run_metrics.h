#pragma once
// The per-run metrics of summary.json's `metrics` object (README, "Run metrics"): extremes and the
// energy budget over the whole run, the pressure noise of its last 10 %, and the error against the
// case's reference (the scene's `reference`). They are measured by the run loop itself, whether the
// probes are on or off, and only read the simulation.
#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <optional>

#include "engine/analysis/oscillation_period.h"
#include "engine/analysis/pressure_noise.h"
#include "engine/analysis/scene_scales.h"
#include "engine/analysis/surge_front.h"
#include "engine/simulation/simulation.h"

namespace ks {

template <int Dim>
class RunMetrics {
 public:
  // Late-window samples of the pressure noise are this many steps apart (each costs about two steps).
  // A sample is taken one step after the velocities are remembered, for the particles' accelerations.
  static constexpr std::int64_t kLateSampleSteps = 50;
  // The late window: the last 10 % of the end time.
  static constexpr double kLateWindowFraction = 0.1;

  RunMetrics(const Scene& scene, const Simulation<Dim>& sim, double initial_energy)
      : initial_energy_(initial_energy),
        late_start_time_((1.0 - kLateWindowFraction) * scene.end_time),
        pressure_noise_(scene, scene_scales(scene)),
        time_survived_(sim.clock().time) {
    add_extremes(sim.measures());
    if (scene.reference == ReferenceKind::column_oscillation) floor_pressure_.emplace(sim);
    if (scene.reference == ReferenceKind::martin_moyce) surge_front_.emplace(sim, scene_scales(scene).g);
  }

  void after_step(const Simulation<Dim>& sim) {
    const StateMeasures& m = sim.measures();
    add_extremes(m);
    max_effective_cfl_ = std::max(max_effective_cfl_, sim.effective_cfl());
    // A blown-up state (non-finite, out of the box, J <= 0) counts for the extremes only.
    if (!m.blow_up_reason.empty()) return;
    time_survived_ = sim.clock().time;
    if (initial_energy_ != 0.0)
      energy_budget_error_ = std::max(
          energy_budget_error_,
          std::abs(m.total_energy() + sim.dissipated_energy() - initial_energy_) / std::abs(initial_energy_));
    const bool in_late_window = sim.clock().time >= late_start_time_ * (1.0 - 1e-12);
    const Particles<Dim>& particles = sim.particles();
    if (velocity_remembered_) {
      vertical_acceleration_.resize(particles.size());
      for (std::size_t p = 0; p < particles.size(); ++p)
        vertical_acceleration_[p] =
            (particles.velocity[p][Dim - 1] - vertical_velocity_by_id_[particles.id[p]]) /
            sim.clock().last_dt;
      const PressureNoiseValues values = pressure_noise_.measure(sim, &vertical_acceleration_);
      late_checkerboard_sum_ += values.checkerboard_index;
      late_hydrostatic_sum_ += values.hydrostatic_error;
      late_dynamic_hydrostatic_sum_ += *values.dynamic_hydrostatic_error;
      late_overfill_sum_ += values.packing_overfill;
      ++late_samples_;
      last_late_sample_step_ = sim.clock().step;
      velocity_remembered_ = false;
    } else if (in_late_window &&
               (late_samples_ == 0 || sim.clock().step - last_late_sample_step_ >= kLateSampleSteps)) {
      vertical_velocity_by_id_.resize(particles.size());
      for (std::size_t p = 0; p < particles.size(); ++p)
        vertical_velocity_by_id_[particles.id[p]] = particles.velocity[p][Dim - 1];
      velocity_remembered_ = true;
    }
    if (floor_pressure_) floor_pressure_->sample(sim);
    if (surge_front_) surge_front_->sample(sim);
  }

  // The metrics beyond the final energies (which the run loop adds).
  nlohmann::json json(const Scene& scene) const {
    auto or_null = [](std::optional<double> value) {
      return value ? nlohmann::json(*value) : nlohmann::json();
    };
    auto late_mean = [&](double sum) {
      return late_samples_ > 0 ? std::optional<double>(sum / late_samples_) : std::nullopt;
    };
    nlohmann::json out = {
        {"time_survived", time_survived_},
        {"energy_budget_error",
         initial_energy_ != 0.0 ? nlohmann::json(energy_budget_error_) : nlohmann::json()},
        {"hydrostatic_error_late", or_null(late_mean(late_hydrostatic_sum_))},
        {"checkerboard_index_late", or_null(late_mean(late_checkerboard_sum_))},
        {"hydrostatic_error_dynamic_late", or_null(late_mean(late_dynamic_hydrostatic_sum_))},
        {"packing_overfill_late", or_null(late_mean(late_overfill_sum_))},
        {"late_samples", late_samples_},
        {"min_J", min_J_},
        {"max_J", max_J_},
        {"max_speed", max_speed_},
        {"max_effective_cfl", max_effective_cfl_},
        {"peak_memory_bytes", peak_memory_bytes()},
        {"reference", to_string(scene.reference)}};
    if (floor_pressure_) {
      const std::optional<double> period = mean_crossing_period(floor_pressure_->signal());
      const double reference = quarter_wave_period(scene);
      out["oscillation_period"] = or_null(period);
      out["oscillation_period_reference"] = reference;
      out["oscillation_period_error"] =
          or_null(period ? std::optional<double>(std::abs(*period / reference - 1.0)) : std::nullopt);
    }
    if (surge_front_) {
      out["surge_front_error"] = or_null(surge_front_->rms_error());
      out["surge_front_points"] = surge_front_->points_compared();
    }
    return out;
  }

 private:
  void add_extremes(const StateMeasures& m) {
    min_J_ = std::min(min_J_, m.min_J);
    max_J_ = std::max(max_J_, m.max_J);
    max_speed_ = std::max(max_speed_, m.max_speed);
  }
  // The process's peak resident set (Linux reports ru_maxrss in KiB): a sweep runs each case in a
  // process of its own, so there it is the run's.
  static long long peak_memory_bytes() {
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    return static_cast<long long>(usage.ru_maxrss) * 1024;
  }

  double initial_energy_, late_start_time_;
  PressureNoise<Dim> pressure_noise_;
  std::optional<FloorPressure<Dim>> floor_pressure_;
  std::optional<SurgeFront<Dim>> surge_front_;
  double time_survived_;
  double energy_budget_error_ = 0.0;
  double late_checkerboard_sum_ = 0.0, late_hydrostatic_sum_ = 0.0, late_dynamic_hydrostatic_sum_ = 0.0,
         late_overfill_sum_ = 0.0;
  int late_samples_ = 0;
  bool velocity_remembered_ = false;
  std::vector<double> vertical_velocity_by_id_, vertical_acceleration_;
  std::int64_t last_late_sample_step_ = 0;
  double min_J_ = 1.0, max_J_ = 1.0, max_speed_ = 0.0, max_effective_cfl_ = 0.0;
};

}  // namespace ks
