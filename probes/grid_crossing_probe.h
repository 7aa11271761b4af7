#pragma once
// Grid crossings, the source of cell-crossing noise with C0 kernels: particles that changed cell this
// step (in all, and in the busiest region of region_cells^d cells), particles lying within
// line_tolerance h of a grid line (where a linear kernel's gradient jumps), and cells that hold a single
// particle (where the P2G sum has no neighbour to average with); the last two, and the regions'
// populations, are a census every `census_interval` steps, held between. The cells' and regions'
// populations are kept up to date from the scan's moves (a particle leaves one cell and enters another),
// so a census copies them; they are counted afresh from the scan's cells only when the probe starts or
// is restored. Event: in some region holding at least four particles, more than `burst_fraction` of them
// changed cell in one step.
#include <stdexcept>

#include "probes/particle_scan.h"
#include "probes/probe.h"

namespace ks {

template <int Dim>
class GridCrossingProbe final : public Probe<Dim> {
 public:
  static constexpr int census_interval = 10;

  GridCrossingProbe(const ProbesSpec::GridCrossing& spec, const Simulation<Dim>& sim,
                    const ParticleScan<Dim>& scan)
      : spec_(spec), scan_(scan) {
    const Grid<Dim>& grid = sim.grid();
    int cell_count = 1;
    for (int d = 0; d < Dim; ++d) {
      regions_[d] = (grid.cells[d] + spec.region_cells - 1) / spec.region_cells;
      cell_count *= grid.cells[d];
    }
    region_of_cell_.resize(cell_count);
    for (int c = 0; c < cell_count; ++c) {
      int rest = c, region = 0, stride = 1;
      for (int d = 0; d < Dim; ++d) {
        region += ((rest % grid.cells[d]) / spec.region_cells) * stride;
        rest /= grid.cells[d], stride *= regions_[d];
      }
      region_of_cell_[c] = region;
    }
    region_particles_.assign(regions_.prod(), 0);
    region_changes_.assign(regions_.prod(), 0);
    region_population_.assign(regions_.prod(), 0);
    cell_population_.assign(cell_count, 0);
  }

  const char* name() const override { return "grid_crossing"; }
  bool watches(StepPoint stage) const override { return stage == StepPoint::end_of_step; }
  std::vector<std::string> columns() const override {
    return {"changed_cell", "busiest_region_changes", "near_grid_line", "single_particle_cells"};
  }
  void append_values(std::vector<double>& row) const override {
    row.push_back(scan_.totals.changed_cell);
    row.push_back(busiest_changes_);
    row.push_back(near_line_);
    row.push_back(single_cells_);
  }

  void observe(StepPoint stage, const Simulation<Dim>& sim, EventLog& log) override {
    follow_moves();
    if (sim.clock().step % census_interval == 0 || !census_taken_) take_census(sim);
    std::fill(region_changes_.begin(), region_changes_.end(), 0);
    for (const auto& move : scan_.moves) ++region_changes_[region_of_cell_[move.cell]];
    busiest_changes_ = 0;
    int burst_region = -1;
    double burst = 0.0;
    for (std::size_t r = 0; r < region_changes_.size(); ++r) {
      busiest_changes_ = std::max(busiest_changes_, region_changes_[r]);
      if (region_particles_[r] >= 4) {
        const double fraction = static_cast<double>(region_changes_[r]) / region_particles_[r];
        if (fraction > burst) burst = fraction, burst_region = static_cast<int>(r);
      }
    }
    if (alarm_.crossed(burst, spec_.burst_fraction, sim.clock().step)) {
      Event e = event_at(stage, sim, name(), "region_changed_fraction");
      e.severity = burst / spec_.burst_fraction;
      e.value = burst;
      e.threshold = spec_.burst_fraction;
      IVec<Dim> lo;
      int rest = burst_region;
      for (int d = 0; d < Dim; ++d) lo[d] = (rest % regions_[d]) * spec_.region_cells, rest /= regions_[d];
      const IVec<Dim> hi = (lo.array() + spec_.region_cells - 1).min(sim.grid().cells.array() - 1).matrix();
      e.where = {{"cells", {{"min", index_json<Dim>(lo)}, {"max", index_json<Dim>(hi)}}}};
      e.details = {{"particles", region_particles_[burst_region]},
                   {"changed_cell", region_changes_[burst_region]}};
      e.message = fmt::format("{:.0f} % of the {} particles of cells {}..{} changed cell in one step",
                              100.0 * burst, region_particles_[burst_region], e.where["cells"]["min"].dump(),
                              e.where["cells"]["max"].dump());
      log.emit(std::move(e));
    }
  }

  nlohmann::json save() const override {
    return {busiest_changes_, single_cells_, near_line_, census_taken_, region_particles_, alarm_.save()};
  }
  void load(const nlohmann::json& memory) override {
    busiest_changes_ = memory.at(0), single_cells_ = memory.at(1), near_line_ = memory.at(2),
    census_taken_ = memory.at(3);
    std::vector<int> region_particles = memory.at(4).get<std::vector<int>>();
    if (region_particles.size() != region_particles_.size())
      throw std::invalid_argument(fmt::format("grid_crossing: {} regions' counts, this scene has {} regions",
                                              region_particles.size(), region_particles_.size()));
    region_particles_ = std::move(region_particles);
    alarm_.load(memory.at(5));
    populations_counted_ = false;  // the scan's cells are restored too: counted afresh at the next step
  }

 private:
  // The cells' and regions' populations and the single-particle cells of the scan's cells after this
  // step's update: this step's moves applied to the last step's, or counted afresh.
  void follow_moves() {
    if (!populations_counted_) {
      std::fill(cell_population_.begin(), cell_population_.end(), 0);
      std::fill(region_population_.begin(), region_population_.end(), 0);
      single_population_ = 0;
      for (const int c : scan_.previous_cell) enter(c);
      populations_counted_ = true;
      return;
    }
    for (const auto& move : scan_.moves) leave(move.from), enter(move.cell);
  }
  // A count going 0 -> 1 makes a single-particle cell, 1 -> 2 unmakes one (and the reverse on leaving).
  void enter(int cell) {
    ++region_population_[region_of_cell_[cell]];
    const int count = ++cell_population_[cell];
    single_population_ += count == 1 ? 1 : (count == 2 ? -1 : 0);
  }
  void leave(int cell) {
    --region_population_[region_of_cell_[cell]];
    const int count = --cell_population_[cell];
    single_population_ += count == 1 ? 1 : (count == 0 ? -1 : 0);
  }

  // Where the particles are now (the scan's cells after this step's update).
  void take_census(const Simulation<Dim>& sim) {
    census_taken_ = true;
    near_line_ = scan_.count_near_grid_lines(sim);
    region_particles_ = region_population_;
    single_cells_ = single_population_;
  }

  ProbesSpec::GridCrossing spec_;
  const ParticleScan<Dim>& scan_;
  IVec<Dim> regions_;
  std::vector<int> region_of_cell_, region_particles_, region_changes_;
  int busiest_changes_ = 0, single_cells_ = 0, near_line_ = 0;  // the census's, held between
  bool census_taken_ = false;
  // The populations now, kept up to date step by step.
  std::vector<int> cell_population_, region_population_;
  int single_population_ = 0;
  bool populations_counted_ = false;
  Alarm alarm_;
};

}  // namespace ks
