#pragma once
// One pass over the particles per step, at end_of_step, shared by every probe and the kick detector (a
// probe set costs about one streaming pass, not one per probe). It keeps what they remember of each
// particle: its velocity (for the acceleration), a recent mean square speed (is it quiet? an exponential
// mean with the quiet window as time constant: no square root per particle), its cell, and, sampled every
// `history_interval` steps, its peak |grad v| and cond(F) (was it highly deformed?). The arrays are in the
// particles' array order (streamed, not gathered by id) and follow the engine's re-sorts through the ids;
// the speeds, velocity changes and peaks are kept in single precision (half the memory traffic, ample for
// an acceleration). It gives this step's aggregates: the extremes with the particle that holds them,
// counts, the particles that changed cell, and the kick detector's candidates. Reduced over fixed chunks
// combined in chunk order: the same values for any thread count.
#include <omp.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <tuple>
#include <type_traits>
#include <vector>

#include "engine/core/fast_floor.h"
#include "engine/executor/gather.h"
#include "engine/executor/parallel_region.h"
#include "engine/scene/scene.h"
#include "engine/simulation/simulation.h"
#include "probes/condition_number.h"
#include "probes/probe.h"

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
    int from;                // the cell it left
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

  // Scans the step just ended: updates every particle's history and gives this step's totals, candidates
  // and moves.
  void update(const Simulation<Dim>& sim) {
    if (sim.resorts() != resorts_) follow_resort(sim.particles().id, sim.resorts());
    const std::int64_t step = sim.clock().step;
    inv_dt_ = sim.step_dt() > 0.0 ? 1.0 / sim.step_dt() : 0.0;
    const int n = static_cast<int>(sim.particles().size()), chunks = (n + kChunk - 1) / kChunk;
    partials_.assign(chunks, ScanTotals{});
    chunk_candidates_.resize(chunks);
    chunk_moves_.resize(chunks);
    const Pass pass = pass_over(sim, history_step(step));
    parallel_region([&] {
#pragma omp for schedule(static)
      for (int c = 0; c < chunks; ++c)
        scan_chunk(pass, c * kChunk, std::min(n, (c + 1) * kChunk), partials_[c], chunk_candidates_[c],
                   chunk_moves_[c]);
    });
    combine_chunks(sim, chunks);
    if (step % limits_.quiet_window == 0) settle_window();
    // The engine's measures bound these: count only when some particle is out of line (rarely).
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
  // Restores the history into a scan built for `sim` (already restored to the checkpoint). Throws
  // std::invalid_argument when an array has another length than this scan keeps for the particles, or a
  // cell index outside the grid (memory no run of this scene wrote).
  void load(const ObserverMemory& memory, const Simulation<Dim>& sim) {
    auto get = [&](const char* name, auto& array) {
      using T = typename std::decay_t<decltype(array)>::value_type;
      const auto found = memory.arrays.find(std::string("scan.") + name);
      if (found == memory.arrays.end()) return;  // an array this scan does not keep
      const std::vector<double>& in = found->second;
      const std::size_t expected = array.size() * (std::is_arithmetic_v<T> ? 1 : Dim);
      if (in.size() != expected)
        throw std::invalid_argument(fmt::format(
            "scan.{}: {} values, where the scan keeps {} for these particles", name, in.size(), expected));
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
    const int cells = sim.grid().cells.prod();
    for (const int cell : previous_cell)
      if (cell < 0 || cell >= cells)
        throw std::invalid_argument(
            fmt::format("scan.previous_cell: cell {} of a grid of {} cells", cell, cells));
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

  // Particles within line_tolerance h of a grid line (a census, not a per-step count), by the threads'
  // shares of the particles.
  int count_near_grid_lines(const Simulation<Dim>& sim) const {
    const double inv_h = 1.0 / sim.grid().h, tolerance = limits_.line_tolerance;
    const std::vector<Vec<Dim>>& position = sim.particles().position;
    const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(position.size());
    int count = 0;
    parallel_region([&] {
#pragma omp for schedule(static) reduction(+ : count)
      for (std::ptrdiff_t p = 0; p < n; ++p) {
        const Vec<Dim>& x = position[p];
        bool near = false;
        for (int d = 0; d < Dim; ++d) {
          const double xc = x[d] * inv_h;
          if (!(std::abs(xc) < 1e9)) continue;  // a blown-up particle is on no line (and fast_floor's range)
          const double offset = xc - fast_floor(xc);
          near |= offset < tolerance || offset > 1.0 - tolerance;
        }
        count += near;
      }
    });
    return count;
  }

  // The linear index of the cell holding x (cell_of's cell).
  static int linear_cell(const Vec<Dim>& x, const Grid<Dim>& grid) {
    const double inv_h = 1.0 / grid.h;
    int linear = 0, stride = 1;
    for (int d = 0; d < Dim; ++d)
      linear += cell_coordinate(x[d], inv_h, grid.cells[d]) * stride, stride *= grid.cells[d];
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

  // Particles a chunk of the reduction: 25 chunks for the reference case, an even split over two threads.
  static constexpr int kChunk = 256;

  // What one step's pass reads and writes: raw pointers to the particles' fields and to the histories, and
  // this step's thresholds, squared where the test compares squares (no square root per particle: the quiet
  // test compares a mean square speed). Each chunk takes its own copy, a local: through the member vectors,
  // every store would make the compiler reload every array's address (they might alias).
  struct Pass {
    const Vec<Dim>* velocity;
    const Vec<Dim>* position;
    const Mat<Dim>* grad_v;       // null but on history steps when the engine gives grad v
    const Mat<Dim>* deformation;  // null but on history steps when cond(F) is tracked
    Vec<Dim>* last_velocity;
    float* recent;  // recent_speed2
    float* change2;
    float* peak_rate;    // peak_grad_v
    float* window_rate;  // window_peak_
    const float* settled;
    std::int64_t* peak_step;
    float* peak_cond;
    float* cond;
    int* last_cell;
    IVec<Dim> cells;
    std::int64_t step;
    double inv_dt, inv_h;
    float blend;                  // the weight of this step's speed in the recent mean square speed
    float quiet_speed2;           // m^2/s^2
    double kick_dv2, strong_dv2;  // (m/s)^2: the velocity changes of the two accelerations in one step
    float deformed_rate;          // 1/s
    double kick_speed2;           // m^2/s^2
  };

  // This step's pass over `sim`'s particles; grad v and F are read only when `sample_history`.
  Pass pass_over(const Simulation<Dim>& sim, bool sample_history) {
    const Particles<Dim>& particles = sim.particles();
    Pass pass;
    pass.velocity = particles.velocity.data();
    pass.position = particles.position.data();
    pass.grad_v =
        sample_history && !sim.velocity_gradient().empty() ? sim.velocity_gradient().data() : nullptr;
    pass.deformation =
        sample_history && limits_.track_condition ? sim.deformation_gradient().data() : nullptr;
    pass.last_velocity = previous_velocity.data();
    pass.recent = recent_speed2.data();
    pass.change2 = velocity_change2_.data();
    pass.peak_rate = peak_grad_v.data();
    pass.window_rate = window_peak_.data();
    pass.settled = settled_peak_grad_v.data();
    pass.peak_step = peak_grad_v_step.data();
    pass.peak_cond = peak_condition.data();
    pass.cond = condition.data();
    pass.last_cell = previous_cell.data();
    pass.cells = sim.grid().cells;
    pass.step = sim.clock().step;
    pass.inv_dt = inv_dt_;
    pass.inv_h = 1.0 / sim.grid().h;
    pass.blend = 1.0f / limits_.quiet_window;
    pass.quiet_speed2 = static_cast<float>(limits_.quiet_speed * limits_.quiet_speed);
    pass.kick_dv2 = std::pow(limits_.kick_acceleration * sim.step_dt(), 2);
    pass.strong_dv2 = std::pow(limits_.strong_acceleration * sim.step_dt(), 2);
    pass.deformed_rate = static_cast<float>(limits_.deformed_grad_v);
    pass.kick_speed2 = limits_.kick_speed * limits_.kick_speed;
    return pass;
  }

  // Particles [begin, end) (at most kChunk): their histories, and the chunk's largest velocity change and
  // cond(F), its candidates and its moves, in array order. The per-particle work is in loops over plain
  // doubles and floats that the compiler vectorises (no branch, no push_back, elementwise operations: the
  // values of the scalar form): the motions, then the cells, kept in the chunk's scratch; the rare
  // candidates and moves are then listed from the scratch.
  static void scan_chunk(const Pass pass, int begin, int end, ScanTotals& partial,
                         std::vector<Candidate>& found, std::vector<Move>& moved) {
    found.clear();
    moved.clear();
    const int n = end - begin;
    ChunkScratch s;
    motions_of(pass, begin, n, s);
    const int changed = cells_of(pass, begin, n, s);
    const ChunkMaxima maxima = maxima_of(s, n);
    // With no motion above the candidates' limits (a NaN passes none of them), the chunk has none.
    if (maxima.dv2 > pass.kick_dv2 || maxima.dv2 > pass.strong_dv2 || maxima.speed2 > pass.kick_speed2)
      for (int k = 0; k < n; ++k)
        if (is_candidate(pass, s, k, begin + k))
          found.push_back({s.cell[k], static_cast<std::uint32_t>(begin + k), std::sqrt(s.dv2[k]) * pass.inv_dt,
                           std::sqrt(s.recent_before[k])});
    if (changed > 0)
      for (int k = 0; k < n; ++k)
        if (s.moved[k]) moved.push_back({static_cast<std::uint32_t>(begin + k), s.cell[k], s.from[k]});
    ScanExtreme stiffest;
    if (pass.grad_v || pass.deformation)
      for (int p = begin; p < end; ++p) update_deformation(pass, p, stiffest);
    partial.acceleration = largest_change(s, maxima.dv2, begin, n), partial.condition = stiffest;
    partial.changed_cell = changed;
  }

  // A chunk's per-particle results between its passes.
  struct ChunkScratch {
    double dv2[kChunk];            // |v^{n+1} - v^n|^2
    double speed2[kChunk];         // |v^{n+1}|^2
    float recent_before[kChunk];   // the recent mean square speed before this step's blend
    int cell[kChunk];              // the linear cell
    int from[kChunk];              // the previous linear cell
    unsigned char moved[kChunk];   // the cell differs from the previous one
  };

  // Takes each particle's velocity for the next step's change, keeps this step's velocity change and
  // blends its speed into the recent mean square speed.
  static void motions_of(const Pass& pass, int begin, int n, ChunkScratch& s) {
    const double* __restrict v = pass.velocity[begin].data();
    double* __restrict last = pass.last_velocity[begin].data();
    float* __restrict change2 = pass.change2 + begin;
    float* __restrict recent = pass.recent + begin;
    const float blend = pass.blend;
#pragma omp simd
    for (int k = 0; k < n; ++k) {
      double dv2 = 0.0, speed2 = 0.0;
      for (int d = 0; d < Dim; ++d) {
        const double vd = v[k * Dim + d], change = vd - last[k * Dim + d];
        dv2 += change * change, speed2 += vd * vd;
        last[k * Dim + d] = vd;
      }
      s.dv2[k] = dv2, s.speed2[k] = speed2;
      change2[k] = static_cast<float>(dv2);
      const float before = recent[k];
      s.recent_before[k] = before;
      recent[k] = before + blend * (static_cast<float>(speed2) - before);
    }
  }

  // The chunk's largest velocity change and speed (squared; a NaN is never the largest, -inf for a chunk
  // of NaNs), two lanes at a time.
  struct ChunkMaxima {
    double dv2, speed2;
  };
  static ChunkMaxima maxima_of(const ChunkScratch& s, int n) {
    constexpr double none = -std::numeric_limits<double>::infinity();
    DoublePair dv2 = {none, none}, speed2 = {none, none};
    int k = 0;
    for (; k + 1 < n; k += 2) {
      DoublePair pair;
      std::memcpy(&pair, &s.dv2[k], sizeof pair);
      dv2 = pair > dv2 ? pair : dv2;
      std::memcpy(&pair, &s.speed2[k], sizeof pair);
      speed2 = pair > speed2 ? pair : speed2;
    }
    ChunkMaxima maxima{std::max(dv2[0], dv2[1]), std::max(speed2[0], speed2[1])};
    if (k < n) {
      if (s.dv2[k] > maxima.dv2) maxima.dv2 = s.dv2[k];
      if (s.speed2[k] > maxima.speed2) maxima.speed2 = s.speed2[k];
    }
    return maxima;
  }

  // The chunk's largest velocity change `largest` and the first particle that has it: what
  // ScanExtreme::take over the chunk in order gives.
  static ScanExtreme largest_change(const ChunkScratch& s, double largest, int begin, int n) {
    ScanExtreme extreme;
    if (largest > extreme.value)
      for (int k = 0; k < n; ++k)
        if (s.dv2[k] == largest) {
          extreme.take(largest, begin + k);
          break;
        }
    return extreme;
  }

  // Each particle's linear cell, kept as its previous cell; returns how many changed cell (flagged in
  // `s.moved`).
  static int cells_of(const Pass& pass, int begin, int n, ChunkScratch& s) {
    const double* __restrict x = pass.position[begin].data();
    int* __restrict last = pass.last_cell + begin;
    const double inv_h = pass.inv_h;
    int changed = 0;
#pragma omp simd reduction(+ : changed)
    for (int k = 0; k < n; ++k) {
      int linear = 0, stride = 1;
      for (int d = 0; d < Dim; ++d)
        linear += cell_coordinate(x[k * Dim + d], inv_h, pass.cells[d]) * stride, stride *= pass.cells[d];
      const bool move = last[k] != linear;
      s.cell[k] = linear, s.from[k] = last[k], s.moved[k] = move, changed += move;
      last[k] = linear;
    }
    return changed;
  }

  // A kick detector's candidate: quiet before, once deformed and now accelerated above kick_acceleration;
  // or accelerated above strong_acceleration; or faster than kick_speed. (Particle k of the chunk, p of
  // the array.)
  static bool is_candidate(const Pass& pass, const ChunkScratch& s, int k, int p) {
    return (s.recent_before[k] < pass.quiet_speed2 && s.dv2[k] > pass.kick_dv2 &&
            pass.settled[p] > pass.deformed_rate) ||
           s.dv2[k] > pass.strong_dv2 || s.speed2[k] > pass.kick_speed2;
  }

  // On history steps: the particle's peak |grad v| (and its step) and this window's peak, its cond(F) and
  // the peak of cond(F), with the chunk's largest cond(F) in `stiffest`.
  static void update_deformation(const Pass& pass, int p, ScanExtreme& stiffest) {
    if (pass.grad_v) {
      const float rate = static_cast<float>(pass.grad_v[p].norm());
      if (rate > pass.peak_rate[p]) pass.peak_rate[p] = rate, pass.peak_step[p] = pass.step;
      if (rate > pass.window_rate[p]) pass.window_rate[p] = rate;
    }
    if (pass.deformation) {
      const double k = condition_number(pass.deformation[p]);
      pass.cond[p] = static_cast<float>(k);
      if (k > pass.peak_cond[p]) pass.peak_cond[p] = static_cast<float>(k);
      stiffest.take(k, p);
    }
  }

  // This step's totals, candidates and moves: the chunks' combined in chunk order (the same for any thread
  // count); the largest acceleration from the largest velocity change, and the engine's largest speed.
  void combine_chunks(const Simulation<Dim>& sim, int chunks) {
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
    totals.acceleration.value = std::sqrt(std::max(totals.acceleration.value, 0.0)) * inv_dt_;
    totals.speed.value = sim.measures().max_speed;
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
    gather_all(source_, resort_scratch_, previous_velocity, recent_speed2, peak_grad_v, peak_grad_v_step,
               settled_peak_grad_v, window_peak_, previous_window_peak_, peak_condition, condition,
               previous_cell);
    ids_ = new_ids;
    resorts_ = resorts;
  }
  // A scratch array for each history array, in follow_resort's order.
  std::tuple<std::vector<Vec<Dim>>, std::vector<float>, std::vector<float>, std::vector<std::int64_t>,
             std::vector<float>, std::vector<float>, std::vector<float>, std::vector<float>, std::vector<float>,
             std::vector<int>>
      resort_scratch_;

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
