#pragma once
// Deep diagnostics of a replay: every particle and node of an event's region (plus a margin), at every
// stage of every traced step, kept in memory and written to trace.h5 (trace_hdf5.cpp), and the first
// step and stage at which a region quantity leaves its bounds.
//
// What is recorded where (engine/simulation/stage_observer.h for the points):
//   particles, at after_p2g, after_grid_update, after_g2p, end_of_step: position, velocity, J, pressure
//     P(J), stress -P I + viscous(L), mass, volume J V0, cell, the stencil's base node and weights; at
//     after_g2p also the acceleration (v after G2P - v before) / dt.
//   nodes, at after_p2g (the grid as P2G left it): mass, momentum, velocity p/m, total force and its
//     split: pressure -sum V sigma_pressure g, viscous -sum V tau g (g = grad w, or MLS-MPM's
//     w D^-1 (x_i - x_p) under solver.force mls, as engine/transfers/p2g.h), gravity sum w m g, and
//     boundary = total - the three (what the walls' mirror images put in; the implicit integrator adds
//     gravity in its grid update, so its total holds none and boundary none of it); at after_grid_update:
//     velocity_new, acceleration (v_new - v) / dt, accelerated (0 where the small-mass rule held the
//     node). The grid is unchanged after that (MUSL's remap aside) and cleared at end_of_step.
// The particle set is fixed at the first traced stage (those inside the node box, plus the event's own
// particles) and followed by id through re-sorts, so every dataset is [step][item][component].
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "engine/core/fast_floor.h"
#include "engine/kernels/stencil.h"
#include "engine/materials/newtonian_viscosity.h"
#include "engine/simulation/simulation.h"
#include "engine/simulation/stage_observer.h"
#include "engine/transfers/p2g.h"

namespace ks {

// One recorded quantity: values[step][item][component], flattened.
struct TraceField {
  std::string name, unit, description;
  int components = 1;
  bool integer = false;  // written as 32-bit integers (indices, flags)
  std::vector<double> values;
};

// Fields of one kind (particles or nodes) at one stage.
struct TraceStage {
  std::string stage;
  std::vector<TraceField> fields;
  TraceField& field(const std::string& name) {
    return *std::find_if(fields.begin(), fields.end(), [&](const TraceField& f) { return f.name == name; });
  }
  const TraceField& field(const std::string& name) const {
    return *std::find_if(fields.begin(), fields.end(), [&](const TraceField& f) { return f.name == name; });
  }
};

struct Trace {
  int dimension = 2;
  nlohmann::json attributes = nlohmann::json::object();  // what the file says of itself
  std::vector<std::int64_t> steps;                       // the step each record is of (clock after it)
  std::vector<double> time, dt, effective_cfl;           // at the step's start, its size, its CFL number
  std::vector<std::uint32_t> particle_ids;
  std::vector<int> node_indices;  // count x dimension physical node indices
  std::vector<double> node_positions;
  std::vector<TraceStage> particles, nodes;
};

// Writes the trace as HDF5 (layout in the README, "trace.h5"), with `context` (what was replayed) among
// the root attributes; throws IoError.
void write_trace(const std::filesystem::path& file, const Trace& trace, const nlohmann::json& context);

// Writes FILE.xdmf beside the trace.h5 FILE that write_trace wrote for `trace`: a temporal collection with
// one member per stage of every traced step, each a spatial collection of two point sets, "particles" (the
// traced particles and their fields at that stage) and "nodes" (the box's nodes and every grid field
// recorded in that step). A stage's time is the step's start plus dt times 1/4, 2/4, 3/4, 1 for
// after_p2g, after_grid_update, after_g2p and end_of_step, so that ParaView plays the stages in order.
// Throws IoError.
void write_trace_xdmf(const std::filesystem::path& file, const Trace& trace);

// Where to look: a box in metres (a point is a box too), grown by margin_cells on every side, and
// particles to follow wherever they are.
struct TraceRegion {
  std::vector<double> min, max;
  std::vector<std::uint32_t> particle_ids;
};

// What "out of bounds" means for the findings (from the scene's probe and kick thresholds).
struct TraceBounds {
  double acceleration = 0.0;  // m/s^2, for nodes (after the grid update) and particles (after G2P)
  double J_min = 0.0, J_max = 0.0;
  double speed = 0.0;  // m/s
  double cfl = 1.0;    // effective CFL number of the step
};

template <int Dim>
class TraceRecorder final : public StageObserver<Dim> {
 public:
  TraceRecorder(TraceRegion region, int margin_cells, std::int64_t first_step, std::int64_t last_step)
      : region_(std::move(region)), margin_(margin_cells), first_(first_step), last_(last_step) {}

  // Stresses need L also for inviscid fluids.
  static ObservedFields needs() { return {.velocity_gradient = true}; }

  void at_point(StepPoint stage, const Simulation<Dim>& sim) override {
    const bool done = stage == StepPoint::end_of_step;
    const std::int64_t step = sim.clock().step + (done ? 0 : 1);
    if (step < first_ || step > last_) return;
    if (!selected_) select(sim);
    if (stage == StepPoint::after_p2g) {
      trace_.steps.push_back(step);
      trace_.time.push_back(sim.clock().time);
      trace_.dt.push_back(sim.step_dt());
      trace_.effective_cfl.push_back(sim.effective_cfl());
    }
    if (trace_.steps.empty()) return;  // the window opened mid-step: start with the next whole one
    record_particles(stage, sim);
    if (stage == StepPoint::after_p2g) record_nodes_after_p2g(sim);
    if (stage == StepPoint::after_grid_update) record_nodes_after_update(sim);
  }

  const Trace& trace() const { return trace_; }

  // The first step and stage at which a region quantity leaves `bounds` (null: none did), the first
  // occurrence of each kind of excursion, and the peak of each quantity over the trace.
  nlohmann::json findings(const TraceBounds& bounds) const;

 private:
  void select(const Simulation<Dim>& sim);
  void record_particles(StepPoint stage, const Simulation<Dim>& sim);
  void record_nodes_after_p2g(const Simulation<Dim>& sim);
  void record_nodes_after_update(const Simulation<Dim>& sim);
  void refresh_lookup(const Simulation<Dim>& sim);
  TraceStage& stage_of(std::vector<TraceStage>& stages, StepPoint stage);

  TraceRegion region_;
  int margin_;
  std::int64_t first_, last_;
  bool selected_ = false;
  Trace trace_;
  IVec<Dim> node_lo_, node_hi_;
  std::vector<int> node_linear_;    // grid index of each traced node
  std::vector<std::size_t> index_;  // array index of each traced particle, refreshed on re-sorts
  std::uint64_t lookup_resorts_ = ~0ull;
  std::vector<Vec<Dim>> velocity_before_;  // after_p2g velocities, for the G2P acceleration
  std::vector<double> pressure_;
};

// ---------------------------------------------------------------------------------------------------

namespace trace_detail {

inline TraceField field(std::string name, std::string unit, std::string description, int components,
                        bool integer = false) {
  return {std::move(name), std::move(unit), std::move(description), components, integer, {}};
}

template <int Dim>
void append(std::vector<double>& values, const Vec<Dim>& v) {
  for (int d = 0; d < Dim; ++d) values.push_back(v[d]);
}
template <int Dim>
void append(std::vector<double>& values, const Mat<Dim>& m) {
  for (int r = 0; r < Dim; ++r)
    for (int c = 0; c < Dim; ++c) values.push_back(m(r, c));
}

// How many steps a stage holds (a run may stop before a step's last stage).
inline std::size_t records(const TraceStage& stage, std::size_t items) {
  const TraceField& f = stage.fields.front();
  return items == 0 ? 0 : f.values.size() / (items * f.components);
}

inline std::string format_index(const std::vector<int>& index, std::size_t item, int dimension) {
  std::string text = "(";
  for (int d = 0; d < dimension; ++d) text += fmt::format("{}{}", d ? ", " : "", index[item * dimension + d]);
  return text + ")";
}

}  // namespace trace_detail

template <int Dim>
void TraceRecorder<Dim>::select(const Simulation<Dim>& sim) {
  selected_ = true;
  const Grid<Dim>& grid = sim.grid();
  // The node box inside the grid whatever the region (one out of the domain, or not finite, gives a box at
  // its edge), and never inverted: the walk below visits lo..hi.
  const auto node_within = [&](double x, int d) {
    return static_cast<int>(!(x >= 0.0) ? 0.0 : std::min(x, static_cast<double>(grid.cells[d])));
  };
  for (int d = 0; d < Dim; ++d) {
    node_lo_[d] = node_within(std::floor(region_.min[d] / grid.h) - margin_, d);
    node_hi_[d] = std::max(node_lo_[d], node_within(std::floor(region_.max[d] / grid.h) + 1 + margin_, d));
  }
  IVec<Dim> node = node_lo_;
  while (true) {  // x fastest
    node_linear_.push_back(grid.index(node));
    for (int d = 0; d < Dim; ++d) {
      trace_.node_indices.push_back(node[d]);
      trace_.node_positions.push_back(node[d] * grid.h);
    }
    int d = 0;
    while (d < Dim && node[d] == node_hi_[d]) node[d] = node_lo_[d], ++d;
    if (d == Dim) break;
    ++node[d];
  }
  const Particles<Dim>& particles = sim.particles();
  std::vector<std::uint32_t> ids = region_.particle_ids;
  for (std::size_t p = 0; p < particles.size(); ++p) {
    bool inside = true;
    for (int d = 0; d < Dim; ++d)
      inside = inside && particles.position[p][d] >= node_lo_[d] * grid.h &&
               particles.position[p][d] <= node_hi_[d] * grid.h;
    if (inside) ids.push_back(particles.id[p]);
  }
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  trace_.particle_ids = std::move(ids);
  trace_.dimension = Dim;
  const MaterialSpec& material = sim.material();
  trace_.attributes = {{"dimension", Dim},
                       {"cell_size", grid.h},
                       {"full_cell_mass", sim.full_cell_mass()},
                       {"min_acceleration_mass", sim.min_acceleration_mass()},
                       {"kernel_support", kernel_support(sim.kernel())},
                       {"density", material.density},
                       {"viscosity", material.viscosity},
                       {"node_box_lo", std::vector<int>(node_lo_.data(), node_lo_.data() + Dim)},
                       {"node_box_hi", std::vector<int>(node_hi_.data(), node_hi_.data() + Dim)},
                       {"margin_cells", margin_}};
  using trace_detail::field;
  const int weights = static_cast<int>(std::pow(kernel_support(sim.kernel()), Dim));
  for (StepPoint stage :
       {StepPoint::after_p2g, StepPoint::after_grid_update, StepPoint::after_g2p, StepPoint::end_of_step}) {
    TraceStage s{to_string(stage), {}};
    s.fields = {field("position", "m", "x_p", Dim),
                field("velocity", "m/s", "v_p", Dim),
                field("J", "1", "det F = V / V0", 1),
                field("pressure", "Pa", "P(J) from the EOS", 1),
                field("stress", "Pa", "Cauchy stress -P(J) I + viscous(L), row-major", Dim * Dim),
                field("mass", "kg", "m_p (per unit thickness in 2D)", 1),
                field("volume", "m^d", "J V0", 1),
                field("cell", "1", "the cell holding x_p", Dim, true),
                field("base_node", "1", "the first node of the kernel's stencil", Dim, true),
                field("weights", "1", "w_ip over the stencil, x fastest from base_node", weights)};
    if (stage == StepPoint::after_g2p)
      s.fields.push_back(field("acceleration", "m/s^2", "(v after G2P - v before) / dt", Dim));
    trace_.particles.push_back(std::move(s));
  }
  trace_.nodes.push_back(
      {to_string(StepPoint::after_p2g),
       {field("mass", "kg", "m_i", 1), field("momentum", "kg m/s", "p_i", Dim),
        field("velocity", "m/s", "p_i / m_i (0 where m_i = 0)", Dim),
        field("force", "N", "f_i, the scattered force (the implicit integrator's update adds m_i g)", Dim),
        field("force_pressure", "N", "-sum_p V_p sigma_pressure grad w_ip, real particles", Dim),
        field("force_viscous", "N", "-sum_p V_p tau_p grad w_ip, real particles", Dim),
        field("force_gravity", "N", "sum_p w_ip m_p g, real particles", Dim),
        field("force_boundary", "N", "f_i - the three scattered: what the walls' mirror images add", Dim)}});
  trace_.nodes.push_back(
      {to_string(StepPoint::after_grid_update),
       {field("velocity_new", "m/s", "v_i + dt f_i / m_i", Dim),
        field("acceleration", "m/s^2", "(v_new - v) / dt", Dim),
        field("accelerated", "1", "0 where m_i = 0 or the small-mass rule held the node", 1, true)}});
}

template <int Dim>
TraceStage& TraceRecorder<Dim>::stage_of(std::vector<TraceStage>& stages, StepPoint stage) {
  return *std::find_if(stages.begin(), stages.end(),
                       [&](const TraceStage& s) { return s.stage == to_string(stage); });
}

template <int Dim>
void TraceRecorder<Dim>::refresh_lookup(const Simulation<Dim>& sim) {
  if (sim.resorts() == lookup_resorts_ && !index_.empty()) return;
  lookup_resorts_ = sim.resorts();
  const Particles<Dim>& particles = sim.particles();
  std::vector<std::size_t> where(particles.size());
  for (std::size_t p = 0; p < particles.size(); ++p) where[particles.id[p]] = p;
  index_.clear();
  for (std::uint32_t id : trace_.particle_ids) index_.push_back(where[id]);
}

template <int Dim>
void TraceRecorder<Dim>::record_particles(StepPoint stage, const Simulation<Dim>& sim) {
  refresh_lookup(sim);
  const Particles<Dim>& particles = sim.particles();
  const Grid<Dim>& grid = sim.grid();
  const std::vector<Mat<Dim>>& L = sim.velocity_gradient();
  const double mu = sim.material().viscosity;
  sim.particle_pressures(pressure_);
  TraceStage& s = stage_of(trace_.particles, stage);
  auto values = [&](int k) -> std::vector<double>& { return s.fields[k].values; };
  const bool g2p = stage == StepPoint::after_g2p;
  if (stage == StepPoint::after_p2g) velocity_before_.resize(index_.size());
  for (std::size_t k = 0; k < index_.size(); ++k) {
    const std::size_t p = index_[k];
    const Vec<Dim>& x = particles.position[p];
    const double J = particles.J[p];
    Mat<Dim> stress = -pressure_[p] * Mat<Dim>::Identity();
    if (!L.empty()) stress += viscous_stress(L[p], mu);
    trace_detail::append<Dim>(values(0), x);
    trace_detail::append<Dim>(values(1), particles.velocity[p]);
    values(2).push_back(J);
    values(3).push_back(pressure_[p]);
    trace_detail::append<Dim>(values(4), stress);
    values(5).push_back(particles.mass[p]);
    values(6).push_back(J * particles.reference_volume[p]);
    for (int d = 0; d < Dim; ++d) values(7).push_back(fast_floor(x[d] / grid.h));
    std::visit(
        [&](const auto& kernel) {
          const Stencil<Dim, std::decay_t<decltype(kernel)>> stencil(kernel, x, grid.h, grid.cells);
          for (int d = 0; d < Dim; ++d) values(8).push_back(stencil.base[d]);
          constexpr int N = std::decay_t<decltype(kernel)>::support;
          const int count = static_cast<int>(std::pow(N, Dim));
          for (int j = 0; j < count; ++j) {
            double w = 1.0;
            for (int d = 0, rest = j; d < Dim; ++d, rest /= N) w *= stencil.w[d][rest % N];
            values(9).push_back(w);
          }
        },
        sim.kernel());
    if (stage == StepPoint::after_p2g) velocity_before_[k] = particles.velocity[p];
    if (g2p) {
      const Vec<Dim> a = (particles.velocity[p] - velocity_before_[k]) / sim.step_dt();
      trace_detail::append<Dim>(values(10), a);
    }
  }
}

template <int Dim>
void TraceRecorder<Dim>::record_nodes_after_p2g(const Simulation<Dim>& sim) {
  const Grid<Dim>& grid = sim.grid();
  const Particles<Dim>& particles = sim.particles();
  const std::size_t count = node_linear_.size();
  std::vector<Vec<Dim>> pressure(count, Vec<Dim>::Zero()), viscous = pressure, gravity = pressure;
  // Which traced node a grid index is (-1: none), over the box's bounding linear range.
  const int first = node_linear_.front(), last = node_linear_.back();
  std::vector<int> slot(last - first + 1, -1);
  for (std::size_t k = 0; k < count; ++k) slot[node_linear_[k] - first] = static_cast<int>(k);
  const std::vector<Mat<Dim>>& volume_stress = sim.volume_stress();
  const std::vector<Mat<Dim>>& L = sim.velocity_gradient();
  const double mu = sim.material().viscosity;
  const int reach = kernel_support(sim.kernel());
  const bool mls = sim.scene().solver.force == ForceKind::mls;
  std::visit(
      [&](const auto& kernel) {
        for (std::size_t p = 0; p < particles.size(); ++p) {
          const Vec<Dim>& x = particles.position[p];
          bool near = true;  // only particles whose stencil can reach the box
          for (int d = 0; d < Dim; ++d)
            near = near && x[d] >= (node_lo_[d] - reach) * grid.h && x[d] <= (node_hi_[d] + reach) * grid.h;
          if (!near) continue;
          Mat<Dim> viscous_part = Mat<Dim>::Zero();
          if (mu > 0.0)
            viscous_part = (particles.J[p] * particles.reference_volume[p]) * viscous_stress(L[p], mu);
          const Mat<Dim> pressure_part = volume_stress[p] - viscous_part;
          using Kernel = std::decay_t<decltype(kernel)>;
          const Stencil<Dim, Kernel> stencil(kernel, x, grid.h, grid.cells);
          const int base = grid.index(stencil.base);
          stencil.for_each_node(grid.stride, [&](int offset, double w, const Vec<Dim>& grad_w,
                                                 const Vec<Dim>& dx) {
            const int i = base + offset;
            if (i < first || i > last || slot[i - first] < 0) return;
            const int k = slot[i - first];
            // The stress's direction at the node by the run's force form (engine/transfers/p2g.h).
            Vec<Dim> direction = grad_w;
            if constexpr (constant_inertia<Kernel>)
              if (mls) direction = stress_force_direction<ForceKind::mls, Kernel>(w, grad_w, dx, 1.0 / grid.h);
            pressure[k] -= pressure_part * direction;
            viscous[k] -= viscous_part * direction;
            gravity[k] += w * particles.mass[p] * sim.gravity();
          });
        }
      },
      sim.kernel());
  TraceStage& s = stage_of(trace_.nodes, StepPoint::after_p2g);
  for (std::size_t k = 0; k < count; ++k) {
    const int i = node_linear_[k];
    s.fields[0].values.push_back(grid.mass[i]);
    trace_detail::append<Dim>(s.fields[1].values, grid.momentum[i]);
    trace_detail::append<Dim>(s.fields[2].values, velocity_from_momentum(grid.momentum[i], grid.mass[i]));
    trace_detail::append<Dim>(s.fields[3].values, grid.force[i]);
    trace_detail::append<Dim>(s.fields[4].values, pressure[k]);
    trace_detail::append<Dim>(s.fields[5].values, viscous[k]);
    trace_detail::append<Dim>(s.fields[6].values, gravity[k]);
    const Vec<Dim> scattered_gravity = sim.model().implicit() ? Vec<Dim>::Zero() : gravity[k];
    trace_detail::append<Dim>(s.fields[7].values,
                              Vec<Dim>(grid.force[i] - pressure[k] - viscous[k] - scattered_gravity));
  }
}

template <int Dim>
void TraceRecorder<Dim>::record_nodes_after_update(const Simulation<Dim>& sim) {
  const Grid<Dim>& grid = sim.grid();
  TraceStage& s = stage_of(trace_.nodes, StepPoint::after_grid_update);
  const double dt = sim.step_dt();
  for (int i : node_linear_) {
    const double m = grid.mass[i];
    trace_detail::append<Dim>(s.fields[0].values, grid.velocity_new[i]);
    trace_detail::append<Dim>(s.fields[1].values, Vec<Dim>((grid.velocity_new[i] - grid.velocity[i]) / dt));
    s.fields[2].values.push_back(m > 0.0 && m >= sim.min_acceleration_mass() ? 1.0 : 0.0);
  }
}

template <int Dim>
nlohmann::json TraceRecorder<Dim>::findings(const TraceBounds& bounds) const {
  // Each kind of excursion, checked in stage order within a step; the first of each is kept.
  nlohmann::json first_of = nlohmann::json::object();
  nlohmann::json first = nullptr;
  const double full = trace_.attributes.value("full_cell_mass", 1.0);
  auto norm = [](const std::vector<double>& v, std::size_t at) {
    double s = 0.0;
    for (int d = 0; d < Dim; ++d) s += v[at + d] * v[at + d];
    return std::sqrt(s);
  };
  auto note = [&](const std::string& kind, std::size_t record, const std::string& stage, nlohmann::json what,
                  const std::string& message) {
    if (first_of.contains(kind)) return;
    what["step"] = trace_.steps[record];
    what["stage"] = stage;
    what["message"] = message;
    // Out of bounds from the first traced step on: the cause may lie earlier (trace more steps).
    what["at_trace_start"] = record == 0;
    first_of[kind] = what;
    if (first.is_null()) first = what;
  };
  const std::size_t P = trace_.particle_ids.size(), Nn = node_linear_.size();
  // The extremes over the whole trace, wherever they are.
  nlohmann::json peaks = nlohmann::json::object();
  auto peak = [&](const std::string& kind, double value, bool larger, std::size_t record,
                  nlohmann::json what) {
    if (peaks.contains(kind) &&
        (larger ? value <= peaks[kind]["value"].get<double>() : value >= peaks[kind]["value"].get<double>()))
      return;
    what["value"] = value;
    what["step"] = trace_.steps[record];
    peaks[kind] = what;
  };
  for (std::size_t r = 0; r < trace_.steps.size(); ++r) {
    if (trace_.effective_cfl[r] > bounds.cfl)
      note("cfl", r, "step", {{"value", trace_.effective_cfl[r]}, {"bound", bounds.cfl}},
           fmt::format("effective CFL {:.3g} > {:.3g}", trace_.effective_cfl[r], bounds.cfl));
    // Grid update: node accelerations (and how light the node was).
    if (r < trace_detail::records(trace_.nodes[1], Nn)) {
      const TraceStage& update = trace_.nodes[1];
      const TraceStage& p2g = trace_.nodes[0];
      std::size_t worst = Nn, largest = Nn;
      double worst_a = bounds.acceleration, largest_a = -1.0;
      for (std::size_t k = 0; k < Nn; ++k) {
        const double a = norm(update.fields[1].values, (r * Nn + k) * Dim);
        if (a > worst_a) worst_a = a, worst = k;
        if (a > largest_a) largest_a = a, largest = k;
      }
      if (largest < Nn) {
        const double m = p2g.fields[0].values[r * Nn + largest];
        peak("node_acceleration", largest_a, true, r,
             {{"node", std::vector<int>(trace_.node_indices.begin() + largest * Dim,
                                        trace_.node_indices.begin() + (largest + 1) * Dim)},
              {"mass", m},
              {"mass_fraction", m / full}});
      }
      if (worst < Nn) {
        const double m = p2g.fields[0].values[r * Nn + worst];
        note("node_acceleration", r, "after_grid_update",
             {{"node", std::vector<int>(trace_.node_indices.begin() + worst * Dim,
                                        trace_.node_indices.begin() + (worst + 1) * Dim)},
              {"mass", m},
              {"mass_fraction", m / full},
              {"acceleration", worst_a},
              {"bound", bounds.acceleration}},
             fmt::format("grid update, node {}: mass {:.3g} kg, {:.3g} % of a full cell, |a| = {:.3g} m/s^2",
                         trace_detail::format_index(trace_.node_indices, worst, Dim), m, 100.0 * m / full,
                         worst_a));
      }
    }
    // After G2P: particle accelerations, J and speed.
    const TraceStage& g2p = trace_.particles[2];
    if (r >= trace_detail::records(g2p, P)) continue;
    std::size_t fast = P, bad_J = P, swift = P;
    double fast_a = bounds.acceleration, swift_v = bounds.speed, J_value = 1.0;
    for (std::size_t k = 0; k < P; ++k) {
      const double a = norm(g2p.field("acceleration").values, (r * P + k) * Dim);
      if (a > fast_a) fast_a = a, fast = k;
      const double v = norm(g2p.field("velocity").values, (r * P + k) * Dim);
      if (v > swift_v) swift_v = v, swift = k;
      const double J = g2p.field("J").values[r * P + k];
      if (bad_J == P && (J < bounds.J_min || J > bounds.J_max || !std::isfinite(J))) bad_J = k, J_value = J;
      const nlohmann::json id = {{"particle", trace_.particle_ids[k]}};
      peak("particle_acceleration", a, true, r, id);
      peak("speed", v, true, r, id);
      peak("min_J", J, false, r, id);
      peak("max_J", J, true, r, id);
    }
    auto where = [&](std::size_t k) {
      const std::vector<double>& x = g2p.field("position").values;
      return nlohmann::json{
          {"particle", trace_.particle_ids[k]},
          {"x", std::vector<double>(x.begin() + (r * P + k) * Dim, x.begin() + (r * P + k + 1) * Dim)}};
    };
    if (fast < P) {
      nlohmann::json what = where(fast);
      what["acceleration"] = fast_a, what["bound"] = bounds.acceleration;
      note("particle_acceleration", r, "after_g2p", what,
           fmt::format("G2P, particle {}: |a| = {:.3g} m/s^2", trace_.particle_ids[fast], fast_a));
    }
    if (bad_J < P) {
      nlohmann::json what = where(bad_J);
      what["J"] = J_value, what["bound"] = {bounds.J_min, bounds.J_max};
      note("J", r, "after_g2p", what,
           fmt::format("G2P, particle {}: J = {:.4g} outside [{}, {}]", trace_.particle_ids[bad_J], J_value,
                       bounds.J_min, bounds.J_max));
    }
    if (swift < P) {
      nlohmann::json what = where(swift);
      what["speed"] = swift_v, what["bound"] = bounds.speed;
      note("speed", r, "after_g2p", what,
           fmt::format("G2P, particle {}: speed {:.3g} m/s", trace_.particle_ids[swift], swift_v));
    }
  }
  return {{"first_out_of_bounds", first}, {"first_of_each", first_of}, {"peaks", peaks}};
}

}  // namespace ks
