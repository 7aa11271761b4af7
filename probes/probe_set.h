#pragma once
// The probes a scene asks for (its `probes` block), the passes over the particles and the nodes they share
// and the kick detector, shown the run as one StageObserver. The run loop reads the series values, the events of each
// step and whether the policy says stop.
#include <map>
#include <memory>

#include "engine/core/stopwatch.h"
#include "probes/cfl_probe.h"
#include "probes/energy_probe.h"
#include "probes/f_condition_probe.h"
#include "probes/grid_scan.h"
#include "probes/grid_crossing_probe.h"
#include "probes/integrity_probe.h"
#include "probes/jacobian_probe.h"
#include "probes/kick_detector.h"
#include "probes/motion_probe.h"
#include "probes/particle_scan.h"
#include "probes/pressure_noise_probe.h"
#include "probes/pressure_solve_probe.h"
#include "probes/small_mass_probe.h"

namespace ks {

template <int Dim>
class ProbeSet final : public StageObserver<Dim> {
 public:
  // Builds the probes for `sim`, at its current state (the run's start).
  ProbeSet(const Scene& scene, const Simulation<Dim>& sim) {
    const ProbesSpec& spec = scene.probes;
    const SceneScales scales = scene_scales(scene);
    ScanLimits limits{.J_min = spec.J.min,
                      .J_max = spec.J.max,
                      .line_tolerance = spec.grid_crossing.line_tolerance,
                      .track_condition = spec.f_condition.enabled};
    KickDetector<Dim>::set_limits(spec.kick, scales, limits);
    if (!spec.kick.enabled)
      limits.kick_speed = limits.kick_acceleration = limits.strong_acceleration =
          std::numeric_limits<double>::infinity();
    scan_ = std::make_unique<ParticleScan<Dim>>(sim, limits);
    if (spec.small_mass.enabled || spec.energy.enabled)
      grid_scan_ = std::make_unique<GridScan<Dim>>(spec.energy.enabled,
                                                   spec.small_mass.enabled ? spec.small_mass.mass_fraction : 0.0);
    if (spec.small_mass.enabled)
      add(std::make_unique<SmallMassProbe<Dim>>(spec.small_mass, scales, *grid_scan_));
    if (spec.energy.enabled) energy_ = add(std::make_unique<EnergyProbe<Dim>>(spec.energy, sim, *grid_scan_));
    if (spec.f_condition.enabled) add(std::make_unique<FConditionProbe<Dim>>(spec.f_condition, *scan_));
    if (spec.grid_crossing.enabled)
      add(std::make_unique<GridCrossingProbe<Dim>>(spec.grid_crossing, sim, *scan_));
    if (spec.J.enabled) add(std::make_unique<JacobianProbe<Dim>>(spec.J, *scan_));
    if (spec.motion.enabled) add(std::make_unique<MotionProbe<Dim>>(spec.motion, scales, *scan_));
    // The implicit integrator passes the acoustic CFL limit by design; its own probe watches its solve.
    const bool implicit = scene.solver.integrator == IntegratorKind::implicit_pressure;
    if (spec.cfl.enabled && !implicit) add(std::make_unique<CflProbe<Dim>>(spec.cfl));
    if (implicit) add(std::make_unique<PressureSolveProbe<Dim>>());
    add(std::make_unique<IntegrityProbe<Dim>>(*scan_));
    if (spec.pressure_noise.enabled)
      add(std::make_unique<PressureNoiseProbe<Dim>>(spec.pressure_noise, scales, scene));
    if (spec.kick.enabled)
      detector_ = std::make_unique<KickDetector<Dim>>(spec.kick, scales, *scan_, energy_);
  }

  // A probe of the caller's own (a program's outside kickscope), which it keeps alive for the run: it is
  // run after the scene's probes, and its columns, events and memory join theirs (its name must be new).
  void attach(Probe<Dim>* probe) {
    probes_.push_back(probe);
    seconds_.push_back(0.0);
  }

  // The fields the engine must compute for these probes.
  ObservedFields needs() const {
    ObservedFields fields = scan_->needs();
    for (const auto& probe : probes_) fields |= probe->needs();
    return fields;
  }

  bool watches(StepPoint point) const override {
    if (point == StepPoint::end_of_step) return true;
    for (const auto& probe : probes_)
      if (probe->watches(point)) return true;
    return false;
  }
  void at_point(StepPoint stage, const Simulation<Dim>& sim) override {
    if (stage == StepPoint::end_of_step) {
      const Stopwatch watch;
      scan_->update(sim);
      scan_seconds_ += watch.seconds();
    }
    if (stage == StepPoint::after_grid_update && grid_scan_) {
      const Stopwatch watch;
      grid_scan_->update(sim);
      grid_scan_seconds_ += watch.seconds();
    }
    for (std::size_t k = 0; k < probes_.size(); ++k)
      if (probes_[k]->watches(stage)) {
        const Stopwatch watch;
        probes_[k]->observe(stage, sim, log_);
        seconds_[k] += watch.seconds();
      }
    if (stage == StepPoint::end_of_step) {
      const Stopwatch watch;
      if (detector_) detector_->observe(sim, log_, step_first_event_);
      detector_seconds_ += watch.seconds();
      step_first_event_ = log_.size();
    }
  }

  // The wall seconds each took in this run so far: the shared particle scan ("particle_scan") and grid
  // scan ("grid_scan", when a probe reads it), each probe by its name, the kick detector ("kick_detector").
  std::map<std::string, double> seconds_by_probe() const {
    std::map<std::string, double> seconds = {{"particle_scan", scan_seconds_}};
    if (grid_scan_) seconds["grid_scan"] = grid_scan_seconds_;
    for (std::size_t k = 0; k < probes_.size(); ++k) seconds[probes_[k]->name()] = seconds_[k];
    if (detector_) seconds["kick_detector"] = detector_seconds_;
    return seconds;
  }

  // Series columns "probe.value", and this step's values in the same order.
  std::vector<std::string> columns() const {
    std::vector<std::string> names;
    for (const auto& probe : probes_)
      for (const std::string& column : probe->columns())
        names.push_back(std::string(probe->name()) + "." + column);
    return names;
  }
  void append_values(std::vector<double>& row) const {
    for (const auto& probe : probes_) probe->append_values(row);
  }

  // Everything the probes remember, for a checkpoint at end_of_step; the events are not in it (the run's
  // events.jsonl has them).
  ObserverMemory save() const {
    ObserverMemory memory;
    scan_->save(memory);
    for (const auto& probe : probes_) memory.values[probe->name()] = probe->save();
    if (detector_) memory.values["kick_detector"] = detector_->save();
    return memory;
  }
  // Puts the probes back as they were at a checkpoint of `sim` (already restored), with the events
  // the run had emitted up to it.
  void load(const ObserverMemory& memory, const Simulation<Dim>& sim, std::vector<Event> events) {
    scan_->load(memory, sim);
    for (const auto& probe : probes_)
      if (memory.values.contains(probe->name())) probe->load(memory.values[probe->name()]);
    if (detector_ && memory.values.contains("kick_detector")) detector_->load(memory.values["kick_detector"]);
    log_.restore(std::move(events));
    step_first_event_ = log_.size();
  }

  const EventLog& log() const { return log_; }
  const EnergyProbe<Dim>* energy() const { return energy_; }  // null when probes.energy is off
  bool kicked() const { return detector_ && detector_->kicked(); }
  std::size_t kicks() const { return detector_ ? static_cast<std::size_t>(detector_->kicks()) : 0; }
  // Events per probe (the kick detector's under "kick_detector"), for the summary.
  std::map<std::string, int> event_counts() const {
    std::map<std::string, int> counts;
    for (const auto& probe : probes_) counts[probe->name()] = 0;
    if (detector_) counts["kick_detector"] = 0;
    for (const Event& e : log_.events()) ++counts[e.probe];
    return counts;
  }

 private:
  template <class P>
  P* add(std::unique_ptr<P> probe) {
    P* raw = probe.get();
    owned_.push_back(std::move(probe));
    probes_.push_back(raw);
    seconds_.push_back(0.0);
    return raw;
  }

  std::unique_ptr<ParticleScan<Dim>> scan_;
  std::unique_ptr<GridScan<Dim>> grid_scan_;  // when the energy or the small-mass probe is on
  std::vector<std::unique_ptr<Probe<Dim>>> owned_;  // the scene's
  std::vector<Probe<Dim>*> probes_;                 // the scene's, then the attached ones, in run order
  std::unique_ptr<KickDetector<Dim>> detector_;
  EnergyProbe<Dim>* energy_ = nullptr;
  EventLog log_;
  std::size_t step_first_event_ = 0;
  std::vector<double> seconds_;  // probes_[k]'s wall seconds
  double scan_seconds_ = 0.0, grid_scan_seconds_ = 0.0, detector_seconds_ = 0.0;
};

}  // namespace ks
