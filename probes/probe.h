#pragma once
// A probe observes a run at the stage boundaries it watches (engine/simulation/stage_observer.h), through the
// const simulation only, and gives per-step values (series columns) and events (events.jsonl). Probes keep
// whatever history they need themselves, indexed by particle id (stable through the engine's re-sorts).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "engine/analysis/scene_scales.h"
#include "engine/simulation/simulation.h"
#include "engine/simulation/stage_observer.h"

namespace ks {

// One finding. `severity` is value / threshold (>= 1 when the threshold is an upper bound); `level`
// sorts events for people: "warning" (a probe's threshold passed), "kick" (the detector), "fatal" (the
// state is unusable).
struct Event {
  std::int64_t step = 0;
  double time = 0.0;
  std::string probe, signal, level = "warning";
  double severity = 1.0, value = 0.0, threshold = 0.0;
  nlohmann::json where = nlohmann::json::object();    // particle or node, position, region
  nlohmann::json details = nlohmann::json::object();  // what else the probe knows
  std::string message;                                // one line for a person

  nlohmann::json to_json() const;
  static Event from_json(const nlohmann::json& json);
};

// An event of the step in progress at `stage` (the clock advances only at end_of_step).
template <int Dim>
Event event_at(StepPoint stage, const Simulation<Dim>& sim, const char* probe, const char* signal) {
  const bool done = stage == StepPoint::end_of_step;
  Event e;
  e.step = sim.clock().step + (done ? 0 : 1);
  e.time = done ? sim.clock().time : sim.clock().time + sim.step_dt();
  e.probe = probe;
  e.signal = signal;
  return e;
}

// The events of a run, in the order they were emitted.
class EventLog {
 public:
  void emit(Event event) { events_.push_back(std::move(event)); }
  // A resumed run's log starts with the events the run had written up to its checkpoint.
  void restore(std::vector<Event> events) { events_ = std::move(events); }
  const std::vector<Event>& events() const { return events_; }
  std::size_t size() const { return events_.size(); }

 private:
  std::vector<Event> events_;
};

template <int Dim>
class Probe {
 public:
  virtual ~Probe() = default;
  virtual const char* name() const = 0;
  virtual ObservedFields needs() const { return {}; }
  virtual bool watches(StepPoint stage) const = 0;
  virtual void observe(StepPoint stage, const Simulation<Dim>& sim, EventLog& log) = 0;
  // Series columns (the probe's name is prefixed by the caller) and their values, in the same order.
  virtual std::vector<std::string> columns() const = 0;
  virtual void append_values(std::vector<double>& row) const = 0;
  // What the probe remembers from step to step, for checkpoints (a resumed run's probes go on as if
  // never stopped).
  virtual nlohmann::json save() const = 0;
  virtual void load(const nlohmann::json& memory) = 0;
};

// A threshold that reports its first crossing, then stays quiet until the value has come back below
// `rearm` times the threshold and `holdoff_steps` have passed: one event per excursion, not one per step.
// A value ten times the last reported one is reported at once (the excursion is escalating).
class Alarm {
 public:
  static constexpr std::int64_t holdoff_steps = 500;
  static constexpr double escalation = 10.0;

  bool crossed(double value, double threshold, std::int64_t step, double rearm = 0.9) {
    if (value < rearm * threshold) armed_ = true;
    if (!(value > threshold)) return false;
    const bool rested = armed_ && step - last_step_ >= holdoff_steps;
    if (!rested && !(value > escalation * last_value_)) return false;
    armed_ = false;
    last_step_ = step;
    last_value_ = value;
    return true;
  }

  nlohmann::json save() const { return {armed_, last_step_, last_value_}; }
  void load(const nlohmann::json& memory) {
    armed_ = memory.at(0), last_step_ = memory.at(1), last_value_ = memory.at(2);
  }

 private:
  bool armed_ = true;
  std::int64_t last_step_ = -holdoff_steps;
  double last_value_ = 0.0;
};

template <int Dim>
nlohmann::json position_json(const Vec<Dim>& x) {
  nlohmann::json out = nlohmann::json::array();
  for (int d = 0; d < Dim; ++d) out.push_back(x[d]);
  return out;
}

template <int Dim>
nlohmann::json index_json(const IVec<Dim>& index) {
  nlohmann::json out = nlohmann::json::array();
  for (int d = 0; d < Dim; ++d) out.push_back(index[d]);
  return out;
}

}  // namespace ks

namespace ks {

// The cell of coordinate x along an axis of `cells` cells: floor(x / h) held in [0, cells - 1] (a NaN and
// -inf to 0, +inf to cells - 1), as x (1 / h) truncated, branch-free (the particle scan's loop vectorises
// it). Every probe places a particle in its cell by it.
inline int cell_coordinate(double x, double inv_h, int cells) {
  double xc = x * inv_h;
  xc = xc > 0.0 ? xc : 0.0;
  const double top = cells - 0.5;
  xc = xc < top ? xc : top;
  return static_cast<int>(xc);  // xc >= 0: truncation is floor
}

// The cell holding x, clamped into the grid.
template <int Dim>
IVec<Dim> cell_of(const Vec<Dim>& x, const Grid<Dim>& grid) {
  IVec<Dim> cell;
  for (int d = 0; d < Dim; ++d) cell[d] = cell_coordinate(x[d], 1.0 / grid.h, grid.cells[d]);
  return cell;
}

}  // namespace ks

namespace ks {

// The array index of particle `id` now (O(n): for events, not for every step).
template <int Dim>
std::size_t index_of(const Particles<Dim>& particles, std::uint32_t id) {
  return static_cast<std::size_t>(std::find(particles.id.begin(), particles.id.end(), id) -
                                  particles.id.begin());
}

template <int Dim>
nlohmann::json particle_where(const Simulation<Dim>& sim, std::uint32_t id) {
  const std::size_t p = index_of(sim.particles(), id);
  nlohmann::json where = {{"particle", id}};
  if (p < sim.particles().size()) {
    where["x"] = position_json<Dim>(sim.particles().position[p]);
    where["cell"] = index_json<Dim>(cell_of<Dim>(sim.particles().position[p], sim.grid()));
  }
  return where;
}

}  // namespace ks
