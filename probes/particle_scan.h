#pragma once
// One pass over the particles per step, at end_of_step, shared by every probe and the kick detector (a
// probe set costs about one streaming pass, not one per probe). It keeps what they remember of each
// particle: its velocity (for the acceleration), a recent mean speed (is it quiet?), its cell, and, sampled
// every `history_interval` steps, its peak |grad v| and cond(F) (was it highly deformed?).
// "Quiet" uses a mean square speed (an exponential mean with the window as time constant): no square
// root per particle. The arrays
// are in the particles' array order (streamed, not gathered by id) and follow the engine's re-sorts
// through the ids; velocities and speeds are kept in single precision (half the memory traffic, ample
// for an acceleration). It gives this step's aggregates: the extremes with the particle that holds them,
// counts, the particles that changed cell, and the kick detector's candidates. Reduced over fixed chunks
// combined in chunk order: the same values for any thread count.
#include <omp.h>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <tuple>
#include <type_traits>
#include <vector>

#include "engine/core/fast_floor.h"
#include "engine/executor/gather.h"
#include "probes/condition_number.h"
#include "probes/probe.h"
#include "engine/scene/scene.h"
#include "engine/simulation/simulation.h"

namespace ks {

// The thresholds the scan applies per particle.
struct ScanLimits {
  double quiet_speed = 0.0;  // m/s: below it, a particle's recent mean speed counts as quiet
  double kick_acceleration =
      0.0;                       // m/s^2: a quiet, once deformed particle accelerated above it is a candidate
  double deformed_grad_v = 0.0;  // 1/s: "once deformed" is a peak |grad v| above it
  double strong_acceleration = 0.0;  // m/s^2: any particle accelerated above it is a candidate
  double kick_speed = 0.0;           // m/s: any particle faster is a candidate
  int quiet_window = 200;            // steps: the time constant of the recent mean speed
  double J_min = 0.0, J_max = 0.0;
  double line_tolerance = 1e-3;  // fraction of h: "on a grid line"
  bool track_condition = false;  // cond(F) (the engine then tracks F)
};

struct ScanExtreme {
  double value = -std::numeric_limits<double>::infinity();
  std::int64_t index = -1;  // array index this step
  void take(double v, std::int64_t p) {
    if (v > value) value = v, index = p;
  }
  void merge(const ScanExtreme& other) {
    if (other.value > value) *this = other;  // chunks in order: the lowest index wins ties
  }
};

struct ScanTotals {
  ScanExtreme speed, acceleration;  // m/s (the engine's max; no index), m/s^2
  ScanExtreme condition;            // cond(F), on history steps
  ScanExtreme J_excess;             // max(J_min / J, J / J_max), when > 1
  int non_finite = 0, outside_domain = 0, J_nonpositive = 0, J_out_of_bounds = 0;
  int changed_cell = 0;
};

template <int Dim>
class ParticleScan {
 public:
  static constexpr int history_interval = 10;

  struct Candidate {
    int cell;                // linear cell index
    std::uint32_t particle;  // array index this step
    double acceleration;     // |v^{n+1} - v^n| / dt, m/s^2
    double recent_speed;     // RMS speed over the window before this step, m/s
  };
  struct Move {
    std::uint32_t particle;  // array index this step
    int cell;                // the cell it moved into
  };

  ParticleScan(const Simulation<Dim>& sim, const ScanLimits& limits) : limits_(limits) {
    const Particles<Dim>& particles = sim.particles();
    const std::size_t n = particles.size();
    ids_ = particles.id;
    resorts_ = sim.resorts();
    previous_velocity.resize(n);
    previous_cell.resize(n);
    for (std::size_t p = 0; p < n; ++p) {
      previous_velocity[p] = particles.velocity[p];
      previous_cell[p] = linear_cell(particles.position[p], sim.grid());
    }
    recent_speed2.assign(n, 0.0f);
    velocity_change2_.assign(n, 0.0f);
    peak_grad_v.assign(n, 0.0f);
    settled_peak_grad_v.assign(n, 0.0f);
    window_peak_.assign(n, 0.0f);
    previous_window_peak_.assign(n, 0.0f);
    peak_grad_v_step.assign(n, 0);
    if (limits_.track_condition) peak_condition.assign(n, 1.0f), condition.assign(n, 1.0f);
  }

  ObservedFields needs() const {
    return {.deformation_gradient = limits_.track_condition, .velocity_gradient = true};
  }
  bool tracks_condition() const { return limits_.track_condition; }
  bool history_step(std::int64_t step) const { return step % history_interval == 0; }

  void update(const Simulation<Dim>& sim) {
    constexpr int chunk = 256;  // 25 chunks for the reference case: an even split over two threads
    const Particles<Dim>& particles = sim.particles();
    if (sim.resorts() != resorts_) follow_resort(particles.id, sim.resorts());
    const Grid<Dim>& grid = sim.grid();
    const std::int64_t step = sim.clock().step;
    const bool sample_history = history_step(step);
    const double inv_dt = sim.step_dt() > 0.0 ? 1.0 / sim.step_dt() : 0.0, inv_h = 1.0 / grid.h;
    inv_dt_ = inv_dt;
    const float blend = 1.0f / limits_.quiet_window;
    const int n = static_cast<int>(particles.size()), chunks = (n + chunk - 1) / chunk;
    partials_.assign(chunks, ScanTotals{});
    chunk_candidates_.resize(chunks);
    chunk_moves_.resize(chunks);
    // Raw pointers in locals: through the member vectors, every store would make the compiler reload
    // every array's address (they might alias).
    const Vec<Dim>* const velocity = particles.velocity.data();
    const Vec<Dim>* const position = particles.position.data();
    const Mat<Dim>* const grad_v =
        sample_history && !sim.velocity_gradient().empty() ? sim.velocity_gradient().data() : nullptr;
    const Mat<Dim>* const deformation =
        sample_history && limits_.track_condition ? sim.deformation_gradient().data() : nullptr;
    Vec<Dim>* const last_velocity = previous_velocity.data();
    float* const recent = recent_speed2.data();
    float* const change2 = velocity_change2_.data();
    float* const peak_rate = peak_grad_v.data();
    float* const window_rate = window_peak_.data();
    const float* const settled = settled_peak_grad_v.data();
    std::int64_t* const peak_step = peak_grad_v_step.data();
    float* const peak_cond = peak_condition.data();
    float* const cond = condition.data();
    int* const last_cell = previous_cell.data();
    const IVec<Dim> cells = grid.cells;
    const float quiet_speed2 = static_cast<float>(limits_.quiet_speed * limits_.quiet_speed);
    const double kick_dv2 = std::pow(limits_.kick_acceleration * sim.step_dt(), 2);
    const double strong_dv2 = std::pow(limits_.strong_acceleration * sim.step_dt(), 2);
    const float deformed_rate = static_cast<float>(limits_.deformed_grad_v);
    const double kick_speed2 = limits_.kick_speed * limits_.kick_speed;
#pragma omp parallel for schedule(static)
    for (int c = 0; c < chunks; ++c) {
      std::vector<Candidate>& found = chunk_candidates_[c];
      std::vector<Move>& moved = chunk_moves_[c];
      found.clear();
      moved.clear();
      // Squares throughout (no square root per particle): the quiet test compares a mean square speed.
      ScanExtreme hardest, stiffest;
      for (int p = c * chunk; p < std::min(n, (c + 1) * chunk); ++p) {
        const Vec<Dim> v = velocity[p];
        const double dv2 = (v - last_velocity[p]).squaredNorm(), speed2 = v.squaredNorm();
        last_velocity[p] = v;
        change2[p] = static_cast<float>(dv2);
        const float before = recent[p];
        recent[p] = before + blend * (static_cast<float>(speed2) - before);
        hardest.take(dv2, p);
        const Vec<Dim> x = position[p];
        int linear = 0, stride = 1;
        for (int d = 0; d < Dim; ++d) {
          // Kept in range (and NaN mapped into it): a blown-up particle must not overflow the floor.
          double xc = x[d] * inv_h;
          if (!(xc > 0.0)) xc = 0.0;
          if (!(xc < cells[d] - 0.5)) xc = cells[d] - 0.5;
          linear += static_cast<int>(xc) * stride, stride *= cells[d];  // xc >= 0: truncation is floor
        }
        if (last_cell[p] != linear) moved.push_back({static_cast<std::uint32_t>(p), linear});
        last_cell[p] = linear;
        if ((before < quiet_speed2 && dv2 > kick_dv2 && settled[p] > deformed_rate) || dv2 > strong_dv2 ||
            speed2 > kick_speed2)
          found.push_back(
              {linear, static_cast<std::uint32_t>(p), std::sqrt(dv2) * inv_dt, std::sqrt(before)});
        if (grad_v) {
          const float rate = static_cast<float>(grad_v[p].norm());
          if (rate > peak_rate[p]) peak_rate[p] = rate, peak_step[p] = step;
          if (rate > window_rate[p]) window_rate[p] = rate;
        }
        if (deformation) {
          const double k = condition_number(deformation[p]);
          cond[p] = static_cast<float>(k);
          if (k > peak_cond[p]) peak_cond[p] = static_cast<float>(k);
          stiffest.take(k, p);
        }
      }
      ScanTotals& t = partials_[c];
      t.acceleration = hardest, t.condition = stiffest;
      t.changed_cell = static_cast<int>(moved.size());
    }
    totals = ScanTotals{};
    candidates.clear();
    moves.clear();
    for (int c = 0; c < chunks; ++c) {
      const ScanTotals& t = partials_[c];
      totals.acceleration.merge(t.acceleration);
      totals.condition.merge(t.condition);
      totals.changed_cell += t.changed_cell;
      candidates.insert(candidates.end(), chunk_candidates_[c].begin(), chunk_candidates_[c].end());
      moves.insert(moves.end(), chunk_moves_[c].begin(), chunk_moves_[c].end());
    }
    totals.acceleration.value = std::sqrt(std::max(totals.acceleration.value, 0.0)) * inv_dt;
    totals.speed.value = sim.measures().max_speed;
    // The engine's measures bound these: count only when some particle is out of line (rarely).
    if (step % limits_.quiet_window == 0) settle_window();
    const StateMeasures& m = sim.measures();
    if (m.state_unusable || m.min_J <= limits_.J_min || m.max_J >= limits_.J_max) count_bad_particles(sim);
  }

  // The history, for a checkpoint taken at end_of_step (the arrays are then in the particles' order).
  void save(ObserverMemory& memory) const {
    auto put = [&](const char* name, const auto& array) {
      std::vector<double>& out = memory.arrays[std::string("scan.") + name];
      out.clear();
      for (const auto& value : array) {
        if constexpr (std::is_arithmetic_v<std::decay_t<decltype(value)>>)
          out.push_back(static_cast<double>(value));
        else
          for (int d = 0; d < Dim; ++d) out.push_back(value[d]);
      }
    };
    for_each_history_array(put);
  }
  // Restores the history into a scan built for `sim` (already restored to the checkpoint).
  void load(const ObserverMemory& memory, const Simulation<Dim>& sim) {
    auto get = [&](const char* name, auto& array) {
      using T = typename std::decay_t<decltype(array)>::value_type;
      const auto found = memory.arrays.find(std::string("scan.") + name);
      if (found == memory.arrays.end()) return;  // an array this scan does not keep
      const std::vector<double>& in = found->second;
      if constexpr (std::is_arithmetic_v<T>) {
        array.resize(in.size());
        for (std::size_t k = 0; k < in.size(); ++k) array[k] = static_cast<T>(in[k]);
      } else {
        array.resize(in.size() / Dim);
        for (std::size_t k = 0; k < array.size(); ++k)
          for (int d = 0; d < Dim; ++d) array[k][d] = static_cast<typename T::Scalar>(in[k * Dim + d]);
      }
    };
    for_each_history_array(get);
    ids_ = sim.particles().id;
    resorts_ = sim.resorts();
  }

  // |v^{n+1} - v^n| / dt of this step, m/s^2.
  double acceleration(std::size_t p) const {
    return std::sqrt(velocity_change2_[p]) * inv_dt_;
  }

  // The RMS speed of a particle over the window before this step (undoing this step's blend).
  double recent_speed_before(std::size_t p, double speed) const {
    const double blend = 1.0 / limits_.quiet_window;
    return blend < 1.0 ? std::sqrt(std::max(0.0, (recent_speed2[p] - blend * speed * speed) / (1.0 - blend)))
                       : 0.0;
  }

  // Particles within line_tolerance h of a grid line (a census, not a per-step count).
  int count_near_grid_lines(const Simulation<Dim>& sim) const {
    const double inv_h = 1.0 / sim.grid().h, tolerance = limits_.line_tolerance;
    int count = 0;
    for (const Vec<Dim>& x : sim.particles().position) {
      bool near = false;
      for (int d = 0; d < Dim; ++d) {
        const double offset = x[d] * inv_h - std::floor(x[d] * inv_h);
        near |= offset < tolerance || offset > 1.0 - tolerance;
      }
      count += near;
    }
    return count;
  }

  static int linear_cell(const Vec<Dim>& x, const Grid<Dim>& grid) {
    int linear = 0, stride = 1;
    for (int d = 0; d < Dim; ++d) {
      double xc = x[d] / grid.h;
      if (!(xc > 0.0)) xc = 0.0;
      if (!(xc < grid.cells[d])) xc = grid.cells[d];
      linear += std::min(fast_floor(xc), grid.cells[d] - 1) * stride, stride *= grid.cells[d];
    }
    return linear;
  }

  // In the particles' array order (index p of sim.particles()).
  std::vector<Vec<Dim>> previous_velocity;  // m/s, after the last update
  std::vector<float> recent_speed2;         // mean |v|^2 over the quiet window (exponential), m^2/s^2
  std::vector<float> peak_grad_v;           // max of |L|_F on history steps, 1/s
  std::vector<std::int64_t> peak_grad_v_step;
  std::vector<float> settled_peak_grad_v;  // the peak over samples at least one quiet window old, 1/s
  std::vector<float> peak_condition;       // max of cond(F) on history steps, when tracked
  std::vector<float> condition;            // cond(F) of the last history step, when tracked
  std::vector<int> previous_cell;          // linear cell index
  // This step.
  ScanTotals totals;
  std::vector<Candidate> candidates;  // in array order
  std::vector<Move> moves;            // in array order

 private:
  template <class F>
  void for_each_history_array(F&& f) {
    visit_history(*this, f);
  }
  template <class F>
  void for_each_history_array(F&& f) const {
    visit_history(*this, f);
  }
  template <class Self, class F>
  static void visit_history(Self& self, F& f) {
    f("previous_velocity", self.previous_velocity);
    f("recent_speed2", self.recent_speed2);
    f("peak_grad_v", self.peak_grad_v);
    f("peak_grad_v_step", self.peak_grad_v_step);
    f("settled_peak_grad_v", self.settled_peak_grad_v);
    f("window_peak", self.window_peak_);
    f("previous_window_peak", self.previous_window_peak_);
    f("peak_condition", self.peak_condition);
    f("condition", self.condition);
    f("previous_cell", self.previous_cell);
  }

  // Every quiet window: the peaks of the window before last become "earlier" (so a peak counts only
  // once it is one to two windows old, and a kick's own deformation never makes itself a hallmark).
  void settle_window() {
    for (std::size_t p = 0; p < settled_peak_grad_v.size(); ++p) {
      settled_peak_grad_v[p] = std::max(settled_peak_grad_v[p], previous_window_peak_[p]);
      previous_window_peak_[p] = window_peak_[p];
      window_peak_[p] = 0.0f;
    }
  }

  void count_bad_particles(const Simulation<Dim>& sim) {
    const Particles<Dim>& particles = sim.particles();
    const Vec<Dim> size = sim.domain_size();
    for (std::size_t p = 0; p < particles.size(); ++p) {
      const Vec<Dim>& x = particles.position[p];
      const double J = particles.J[p];
      const bool finite = x.allFinite() && particles.velocity[p].allFinite() && std::isfinite(J);
      totals.non_finite += !finite;
      totals.outside_domain += finite && ((x.array() < 0.0).any() || (x.array() > size.array()).any());
      totals.J_nonpositive += J <= 0.0;
      const double excess = J > 0.0 ? std::max(limits_.J_min / J, J / limits_.J_max) : 1e300;
      if (excess > 1.0) ++totals.J_out_of_bounds, totals.J_excess.take(excess, static_cast<std::int64_t>(p));
    }
  }

  // The engine re-sorted its particles: new[k] = old[where ids_ had new_ids[k]].
  void follow_resort(const std::vector<std::uint32_t>& new_ids, std::uint64_t resorts) {
    // The same list as visit_history: every array that carries over from step to step.
    old_index_.resize(ids_.size());
    for (std::size_t k = 0; k < ids_.size(); ++k) old_index_[ids_[k]] = static_cast<std::uint32_t>(k);
    source_.resize(new_ids.size());
    for (std::size_t k = 0; k < new_ids.size(); ++k) source_[k] = old_index_[new_ids[k]];
    reorder(previous_velocity);
    reorder(recent_speed2);
    reorder(peak_grad_v);
    reorder(peak_grad_v_step);
    reorder(settled_peak_grad_v);
    reorder(window_peak_);
    reorder(previous_window_peak_);
    reorder(peak_condition);
    reorder(condition);
    reorder(previous_cell);
    ids_ = new_ids;
    resorts_ = resorts;
  }
  template <class T>
  void reorder(std::vector<T>& array) {
    gather(array, source_, std::get<std::vector<T>>(scratch_));
  }
  std::tuple<std::vector<Vec<Dim>>, std::vector<float>, std::vector<std::int64_t>, std::vector<int>> scratch_;

  ScanLimits limits_;
  std::vector<std::uint32_t> ids_, old_index_, source_;
  std::uint64_t resorts_ = 0;
  std::vector<ScanTotals> partials_;
  std::vector<std::vector<Candidate>> chunk_candidates_;
  std::vector<std::vector<Move>> chunk_moves_;
  std::vector<float> window_peak_, previous_window_peak_;  // this quiet window's and the last one's
  std::vector<float> velocity_change2_;                    // |v^{n+1} - v^n|^2 of this step
  double inv_dt_ = 0.0;
};

}  // namespace ks
