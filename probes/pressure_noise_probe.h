#pragma once
// Pressure noise, every `interval` steps:
//   checkerboard index  RMS over the particles of (P_p - P~_p) / (rho0 g H), with P~ the pressure smoothed
//                       by a quadratic B-spline projection onto the nodes and back
//                       (P_i = sum_p w_ip m_p P_p / sum_p w_ip m_p, P~_p = sum_i w_ip P_i / sum_i w_ip over
//                       nodes with mass): the cell-scale oscillation a smooth field does not have. The
//                       kernel is fixed, whatever the scheme's, so that variants are measured alike.
//   hydrostatic error   RMS of (P_p - P_hyd) / (rho0 g H), P_hyd the column-weight reference of
//                       PROBLEM.md (analysis/hydrostatic.h); near 0 only for water at rest.
// The values hold between evaluations (NaN before the first). Event: the checkerboard index passes
// `checkerboard_threshold`.
#include <limits>

#include "analysis/hydrostatic.h"
#include "kernels/quadratic_bspline.h"
#include "kernels/stencil.h"
#include "probes/probe.h"

namespace ks {

template <int Dim>
class PressureNoiseProbe final : public Probe<Dim> {
 public:
  PressureNoiseProbe(const ProbesSpec::PressureNoise& spec, const SceneScales& scales, const Scene& scene)
      : spec_(spec), scales_(scales), layer_(scene.cell_size / scene.bodies.front().particles_per_cell) {}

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
    const Particles<Dim>& particles = sim.particles();
    sim.particle_pressures(pressure_);
    smooth(sim);
    const std::vector<double> reference = column_weight_pressure(particles, sim.grid().h, layer_, scales_.g);
    double noise = 0.0, error = 0.0;
    for (std::size_t p = 0; p < particles.size(); ++p) {
      noise += (pressure_[p] - smoothed_[p]) * (pressure_[p] - smoothed_[p]);
      error += (pressure_[p] - reference[p]) * (pressure_[p] - reference[p]);
    }
    const double n = static_cast<double>(particles.size());
    checkerboard_ = std::sqrt(noise / n) / scales_.hydrostatic_scale;
    hydrostatic_error_ = std::sqrt(error / n) / scales_.hydrostatic_scale;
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
  void smooth(const Simulation<Dim>& sim) {
    const Grid<Dim>& grid = sim.grid();
    const Particles<Dim>& particles = sim.particles();
    const QuadraticBSplineKernel kernel;
    nodal_mass_.assign(grid.node_count(), 0.0);
    nodal_pressure_.assign(grid.node_count(), 0.0);
    for (std::size_t p = 0; p < particles.size(); ++p) {
      const Stencil<Dim, QuadraticBSplineKernel> stencil(kernel, particles.position[p], grid.h, grid.cells);
      const int base = grid.index(stencil.base);
      const double m = particles.mass[p], mP = m * pressure_[p];
      stencil.for_each_node(grid.stride, [&](int offset, double w, const Vec<Dim>&, const Vec<Dim>&) {
        nodal_mass_[base + offset] += w * m;
        nodal_pressure_[base + offset] += w * mP;
      });
    }
    smoothed_.resize(particles.size());
    const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(particles.size());
#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t p = 0; p < n; ++p) {
      const Stencil<Dim, QuadraticBSplineKernel> stencil(kernel, particles.position[p], grid.h, grid.cells);
      const int base = grid.index(stencil.base);
      double sum = 0.0, weight = 0.0;
      stencil.for_each_node(grid.stride, [&](int offset, double w, const Vec<Dim>&, const Vec<Dim>&) {
        const int i = base + offset;
        if (nodal_mass_[i] > 0.0) sum += w * nodal_pressure_[i] / nodal_mass_[i], weight += w;
      });
      smoothed_[p] = weight > 0.0 ? sum / weight : pressure_[p];
    }
  }

  ProbesSpec::PressureNoise spec_;
  SceneScales scales_;
  double layer_;
  std::vector<double> pressure_, smoothed_, nodal_mass_, nodal_pressure_;
  double checkerboard_ = std::numeric_limits<double>::quiet_NaN();
  double hydrostatic_error_ = std::numeric_limits<double>::quiet_NaN();
  Alarm alarm_;
};

}  // namespace ks
