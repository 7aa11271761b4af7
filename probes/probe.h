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

// Calls f(node index) for every physical node (no ghosts) of `range`, x fastest.
template <int Dim, class F>
void for_each_physical_node(const NodeRange<Dim>& range, const IVec<Dim>& cells, F&& f) {
  IVec<Dim> lo, hi;
  for (int d = 0; d < Dim; ++d) lo[d] = std::max(range.lo[d], 0), hi[d] = std::min(range.hi[d], cells[d]);
  if ((hi.array() < lo.array()).any()) return;
  IVec<Dim> node = lo;
  while (true) {
    f(node);
    int d = 0;
    while (d < Dim && ++node[d] > hi[d]) node[d] = lo[d], ++d;
    if (d == Dim) return;
  }
}

// Calls f(i, node, count) for every run of physical nodes of `range` along x (no ghosts): the run starts at
// node `node` (linear index i of `grid`) and holds `count` nodes, i .. i + count - 1; the runs come in the
// order of for_each_physical_node, so a sum over them adds the nodes in its order.
template <int Dim, class F>
void for_each_physical_x_run(const NodeRange<Dim>& range, const Grid<Dim>& grid, F&& f) {
  NodeRange<Dim> rows = range;
  rows.lo[0] = std::max(range.lo[0], 0);
  rows.hi[0] = rows.lo[0];
  const int count = std::min(range.hi[0], grid.cells[0]) - rows.lo[0] + 1;
  if (count <= 0) return;
  for_each_physical_node(rows, grid.cells, [&](const IVec<Dim>& node) { f(grid.index(node), node, count); });
}

// The physical rows of `range` (slabs across the last axis, ghosts left out): how many, and row r as a
// range of its own, for probes that reduce over the nodes row by row in parallel and combine the rows in
// order (the same value for any thread count).
template <int Dim>
struct PhysicalRows {
  // Below this many nodes a pass costs less than handing part of it to the other threads.
  static constexpr long kNodesWorthThreads = 1 << 11;

  NodeRange<Dim> range;
  int first = 0, count = 0;
  long nodes = 0;  // in all the rows
  PhysicalRows(const NodeRange<Dim>& active, const IVec<Dim>& cells) : range(active) {
    first = std::max(active.lo[Dim - 1], 0);
    count = std::max(0, std::min(active.hi[Dim - 1], cells[Dim - 1]) - first + 1);
    nodes = count;
    for (int d = 0; d < Dim - 1; ++d)
      nodes *= std::max(0, std::min(active.hi[d], cells[d]) - std::max(active.lo[d], 0) + 1);
  }
  // Whether the rows are worth sharing among the threads (the result is the same either way).
  bool worth_threads() const { return nodes >= kNodesWorthThreads; }
  NodeRange<Dim> row(int r) const {
    NodeRange<Dim> slab = range;
    slab.lo[Dim - 1] = slab.hi[Dim - 1] = first + r;
    return slab;
  }
};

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
