#pragma once
// Small nodal mass: nodes lighter than `mass_fraction` of a full cell (rho0 h^d) that carry force, after
// the grid update. a_i = f_i / m_i explodes as m_i -> 0, and the node's velocity still reaches the
// particles that touch it. Values: how many there are, the smallest mass (fraction of a full cell), and
// the largest acceleration actually applied to one (the engine skips nodes below
// solver.small_mass_fraction). Event: that acceleration passes `acceleration_g` g.
#include <limits>

#include "probes/probe.h"

namespace ks {

template <int Dim>
class SmallMassProbe final : public Probe<Dim> {
 public:
  SmallMassProbe(const ProbesSpec::SmallMass& spec, const SceneScales& scales) : spec_(spec), g_(scales.g) {}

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
    const double full = sim.full_cell_mass(), limit = spec_.mass_fraction * full;
    const double applied_from = sim.min_acceleration_mass();
    // Rows of nodes (in parallel on a large grid), combined in row order (the first node wins a tie).
    const PhysicalRows<Dim> rows(sim.active_nodes(), grid.cells);
    rows_.assign(rows.count, Row{});
#pragma omp parallel for schedule(static) if (rows.worth_threads())
    for (int r = 0; r < rows.count; ++r) {
      Row& row = rows_[r];
      const double* const mass = grid.mass.data();
      for_each_physical_x_run(rows.row(r), grid, [&](int first, const IVec<Dim>& node, int count) {
        for (int k = 0; k < count; ++k) {
          const double m = mass[first + k];
          if (!(m > 0.0 && m < limit)) continue;  // most nodes: full or empty
          const double f = grid.force[first + k].norm();
          if (f == 0.0) continue;
          ++row.count;
          row.min_mass = std::min(row.min_mass, m);
          const double a = m >= applied_from ? f / m : 0.0;
          if (a > row.max_acceleration) {
            row.max_acceleration = a, row.worst = node, row.worst_mass = m;
            row.worst[0] += k;
          }
        }
      });
    }
    Row all;
    for (const Row& row : rows_) {
      all.count += row.count;
      all.min_mass = std::min(all.min_mass, row.min_mass);
      if (row.max_acceleration > all.max_acceleration)
        all.max_acceleration = row.max_acceleration, all.worst = row.worst, all.worst_mass = row.worst_mass;
    }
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
  struct Row {
    int count = 0;
    double min_mass = std::numeric_limits<double>::infinity(), max_acceleration = 0.0, worst_mass = 0.0;
    IVec<Dim> worst = IVec<Dim>::Zero();
  };

  ProbesSpec::SmallMass spec_;
  std::vector<Row> rows_;
  double g_;
  Alarm alarm_;
  int count_ = 0;
  double min_fraction_ = 0.0, max_acceleration_ = 0.0;
};

}  // namespace ks
