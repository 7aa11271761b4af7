#pragma once
// Small nodal mass: nodes lighter than `mass_fraction` of a full cell (rho0 h^d) that carry force, after
// the grid update. a_i = f_i / m_i explodes as m_i -> 0, and the node's velocity still reaches the
// particles that touch it. Values: how many there are, the smallest mass (fraction of a full cell), and
// the largest acceleration actually applied to one (the engine skips nodes below
// solver.small_mass_fraction). Event: that acceleration passes `acceleration_g` g.
#include <limits>

#include "probes/grid_scan.h"
#include "probes/probe.h"

namespace ks {

template <int Dim>
class SmallMassProbe final : public Probe<Dim> {
 public:
  // `grid` is the probe set's pass over the nodes (looking for nodes below spec.mass_fraction), updated at
  // after_grid_update before this probe looks.
  SmallMassProbe(const ProbesSpec::SmallMass& spec, const SceneScales& scales, const GridScan<Dim>& grid)
      : spec_(spec), grid_(grid), g_(scales.g) {}

  const char* name() const override { return "small_mass"; }
  bool watches(StepPoint stage) const override { return stage == StepPoint::after_grid_update; }
  std::vector<std::string> columns() const override {
    return {"count", "min_mass_fraction", "max_acceleration_g"};
  }
  void append_values(std::vector<double>& row) const override {
    row.push_back(count_);
    row.push_back(min_fraction_);
    row.push_back(max_acceleration_ / g_);
  }

  void observe(StepPoint stage, const Simulation<Dim>& sim, EventLog& log) override {
    const Grid<Dim>& grid = sim.grid();
    const double full = sim.full_cell_mass();
    const typename GridScan<Dim>::LightNodes& all = grid_.totals().light;
    count_ = all.count;
    min_fraction_ = all.count > 0 ? all.min_mass / full : std::numeric_limits<double>::quiet_NaN();
    max_acceleration_ = all.max_acceleration;
    const double threshold = spec_.acceleration_g * g_;
    if (alarm_.crossed(max_acceleration_, threshold, sim.clock().step)) {
      Event e = event_at(stage, sim, name(), "max_acceleration_g");
      e.severity = max_acceleration_ / threshold;
      e.value = max_acceleration_ / g_;
      e.threshold = spec_.acceleration_g;
      e.where = {{"node", index_json<Dim>(all.worst)},
                 {"x", position_json<Dim>(grid.node_position(all.worst))}};
      e.details = {{"mass", all.worst_mass},
                   {"mass_fraction", all.worst_mass / full},
                   {"small_nodes", count_},
                   {"velocity_change", sim.step_dt() * max_acceleration_}};
      e.message = fmt::format("node {} with {:.2g} % of a full cell's mass accelerated at {:.3g} g",
                              e.where["node"].dump(), 100.0 * all.worst_mass / full, max_acceleration_ / g_);
      log.emit(std::move(e));
    }
  }

  nlohmann::json save() const override {
    return {count_, min_fraction_, max_acceleration_, alarm_.save()};
  }
  void load(const nlohmann::json& memory) override {
    count_ = memory.at(0),
    min_fraction_ =
        memory.at(1).is_null() ? std::numeric_limits<double>::quiet_NaN() : memory.at(1).get<double>(),
    max_acceleration_ = memory.at(2), alarm_.load(memory.at(3));
  }

 private:
  ProbesSpec::SmallMass spec_;
  const GridScan<Dim>& grid_;
  double g_;
  Alarm alarm_;
  int count_ = 0;
  double min_fraction_ = 0.0, max_acceleration_ = 0.0;
};

}  // namespace ks
