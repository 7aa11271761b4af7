#pragma once
// The kick detector: says when and where a kick happened, a sudden, non-physical acceleration of a region,
// and whether it bears the hallmark of the kinematic anomaly: a region quiet now that was highly deformed
// earlier. Once per step, at end_of_step after the other probes, O(particles).
//
// Inputs: the particle scan's candidates and per-particle histories (probes/particle_scan.h), the energy
// probe's window rise of E + D (probes/energy_probe.h), the particles, the scene's scales (g, H and the
// free-fall speed sqrt(2 g H)) and the thresholds of probes.kick (ProbesSpec::Kick).
// Emits: for each region found, an event of probe `kick_detector`, signal `kick` (level kick) or `impact`
// (level warning), that names the region (particle ids, cells, box), what triggered it (each signal against
// its threshold, the strongest giving the event its value, and the other probes' events of the step) and
// its history (how quiet it was, how deformed it had been: peak |grad v| and when, peak cond(F)), with
// `hallmark` true when it was both quiet and once highly deformed. kicks() counts the kicks.
//
// The rule:
//   1. Candidates, flagged by the particle scan:
//      a. the hallmark: RMS speed over the quiet window below quiet_speed_fraction sqrt(2 g H), peak
//         |grad v| above deformed_grad_v at least one quiet window ago, and now accelerated above
//         acceleration_g g;
//      b. accelerated above strong_acceleration_g g (no flow in the box gives that), or faster than
//         speed_factor sqrt(2 g H);
//      c. when E + D rises past the energy probe's threshold, the particles whose speed jumped most above
//         their recent mean (at least half the largest jump): where the energy from nowhere went.
//   2. Regions: candidates grouped by cell adjacency (cells touching at a face, an edge or a corner).
//   3. A kick: a region of at least min_particles candidates that does not overlap (within two cells) a
//      region reported within the last refractory_steps steps.
//   4. An impact, not a kick: no energy from nowhere, the region no faster than speed_factor sqrt(2 g H),
//      and a particle outside it that has kept a speed u over the whole quiet window closing on it at u
//      from within a stencil's reach, with u max(u, c) / h at least the region's acceleration and the
//      region no faster than its recent speed plus u. The event names the arriving particle.
//      probes.kick.explain_impacts = false reports impacts as kicks.
//      Why: a body arriving at u and stopped within a cell decelerates at about u^2 / h where the fluid
//      gives way, and at about u c / h where its stiffness does not: the water-hammer pressure rho c u
//      stops it in the time h / c a sound wave takes to cross the cell, c = sqrt(K_t / rho) the region's
//      sound speed. Neither gives the hit region more speed than u.
//
// Sources: docs/probes.md, "The kick detector" and "The kick event" (every threshold with its default, and
// the event's keys); reports/kinematic-anomaly.md, section 3 E (the impacts of the dam break: splash
// falling back down the walls, the water hammer of stiff water); Joukowsky's water-hammer relation
// dp = rho c u.
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <tuple>
#include <vector>

#include "probes/energy_probe.h"
#include "probes/particle_scan.h"
#include "probes/probe.h"

namespace ks {

template <int Dim>
class KickDetector {
 public:
  KickDetector(const ProbesSpec::Kick& spec, const SceneScales& scales, const ParticleScan<Dim>& scan,
               const EnergyProbe<Dim>* energy)
      : spec_(spec), scales_(scales), scan_(scan), energy_(energy) {}

  // What the particle scan must flag as candidates for this detector.
  static void set_limits(const ProbesSpec::Kick& spec, const SceneScales& scales, ScanLimits& limits) {
    limits.quiet_speed = spec.quiet_speed_fraction * scales.free_fall_speed;
    limits.kick_acceleration = spec.acceleration_g * scales.g;
    limits.deformed_grad_v = spec.deformed_grad_v;
    limits.strong_acceleration = spec.strong_acceleration_g * scales.g;
    limits.kick_speed = spec.speed_factor * scales.free_fall_speed;
    limits.quiet_window = spec.quiet_window_steps;
  }

  // Looks at the step just ended; `first_event` is where this step's probe events begin in the log.
  void observe(const Simulation<Dim>& sim, EventLog& log, std::size_t first_event) {
    const Particles<Dim>& particles = sim.particles();
    const bool energy_rise = energy_ && energy_->rise() > energy_->rise_threshold();
    candidates_ = scan_.candidates;
    // Energy from nowhere: the particles whose speed jumped most above their recent mean are where it went.
    if (energy_rise) {
      jumps_.resize(particles.size());
      double largest_jump = 0.0;
      for (std::size_t p = 0; p < particles.size(); ++p) {
        const double speed = particles.velocity[p].norm();
        jumps_[p] = speed - scan_.recent_speed_before(p, speed);
        largest_jump = std::max(largest_jump, jumps_[p]);
      }
      for (std::size_t p = 0; largest_jump > 0.0 && p < particles.size(); ++p)
        if (jumps_[p] >= 0.5 * largest_jump)
          candidates_.push_back({scan_.previous_cell[p], static_cast<std::uint32_t>(p), scan_.acceleration(p),
                                 particles.velocity[p].norm() - jumps_[p]});
    }
    if (candidates_.empty()) return;
    // By cell and particle; a particle listed twice keeps its entry with the acceleration.
    std::sort(candidates_.begin(), candidates_.end(), [](const Candidate& a, const Candidate& b) {
      return std::tie(a.cell, a.particle, b.acceleration) < std::tie(b.cell, b.particle, a.acceleration);
    });
    candidates_.erase(std::unique(candidates_.begin(), candidates_.end(),
                                  [](const Candidate& a, const Candidate& b) {
                                    return a.cell == b.cell && a.particle == b.particle;
                                  }),
                      candidates_.end());
    for (const std::vector<Candidate>& region : regions(sim.grid())) {
      if (static_cast<int>(region.size()) < spec_.min_particles) continue;
      report(sim, region, energy_rise, log, first_event);
    }
  }

  nlohmann::json save() const {
    nlohmann::json reported = nlohmann::json::array();
    for (const Reported& r : reported_)
      reported.push_back({r.step, index_json<Dim>(r.lo), index_json<Dim>(r.hi)});
    return {kicks_, reported};
  }
  void load(const nlohmann::json& memory) {
    kicks_ = memory.at(0);
    reported_.clear();
    for (const nlohmann::json& r : memory.at(1)) {
      Reported entry{r.at(0).get<std::int64_t>(), IVec<Dim>::Zero(), IVec<Dim>::Zero()};
      for (int d = 0; d < Dim; ++d) entry.lo[d] = r.at(1).at(d), entry.hi[d] = r.at(2).at(d);
      reported_.push_back(entry);
    }
  }

  bool kicked() const { return kicks_ > 0; }
  int kicks() const { return kicks_; }

 private:
  using Candidate = typename ParticleScan<Dim>::Candidate;
  struct Arrival {
    double closing_speed = 0.0;           // min(closing speed now, sustained speed), m/s
    double distance = 0.0;                // m
    std::uint32_t arriving = 0, hit = 0;  // array indices
  };

  // The fastest sound speed among the region's particles, sqrt(K_t(J) J / rho0).
  static double region_sound_speed(const Simulation<Dim>& sim, const std::vector<Candidate>& region) {
    const double rho0 = sim.material().density;
    double fastest = 0.0;
    for (const Candidate& c : region) {
      const double J = sim.particles().J[c.particle];
      if (!(J > 0.0)) continue;
      const double K_t = std::visit([&](const auto& e) { return e.tangent_bulk_modulus(J); }, sim.eos());
      fastest = std::max(fastest, std::sqrt(K_t * J / rho0));
    }
    return fastest;
  }

  // The fastest particle outside the region closing on one of its particles from within a stencil's
  // reach, at the lesser of its closing speed and its sustained speed over the quiet window (so that a
  // neighbour kicked in the same step does not count as arriving).
  Arrival fastest_arrival(const Simulation<Dim>& sim, const std::vector<Candidate>& region,
                          double slowest_that_explains) const {
    const Particles<Dim>& particles = sim.particles();
    const double reach = kernel_support(sim.kernel()) * sim.grid().h;
    std::vector<std::uint32_t> members;
    for (const Candidate& c : region) members.push_back(c.particle);
    std::sort(members.begin(), members.end());
    Arrival best;
    for (std::size_t q = 0; q < particles.size(); ++q) {
      const double sustained = scan_.recent_speed_before(q, particles.velocity[q].norm());
      if (sustained < slowest_that_explains || std::binary_search(members.begin(), members.end(), q))
        continue;
      for (const std::uint32_t p : members) {
        const Vec<Dim> gap = particles.position[p] - particles.position[q];
        if ((gap.array().abs() >= reach).any()) continue;
        const double distance = gap.norm();
        if (distance == 0.0) continue;
        const double closing =
            std::min((particles.velocity[q] - particles.velocity[p]).dot(gap) / distance, sustained);
        if (closing > best.closing_speed) best = {closing, distance, static_cast<std::uint32_t>(q), p};
      }
    }
    return best;
  }

  struct Reported {
    std::int64_t step;
    IVec<Dim> lo, hi;
  };

  static IVec<Dim> cell_coordinates(int index, const Grid<Dim>& grid) {
    IVec<Dim> cell;
    for (int d = 0; d < Dim; ++d) cell[d] = index % grid.cells[d], index /= grid.cells[d];
    return cell;
  }

  // Connected groups of candidate cells (3^d - 1 neighbours), each with its candidates, in order of
  // their lowest cell: a flood fill over the sorted candidate list (binary search for a neighbour).
  std::vector<std::vector<Candidate>> regions(const Grid<Dim>& grid) {
    std::vector<int> cells;
    for (const Candidate& c : candidates_)
      if (cells.empty() || cells.back() != c.cell) cells.push_back(c.cell);
    std::vector<int> label(cells.size(), -1);
    int labels = 0;
    std::vector<int> stack;
    for (std::size_t seed = 0; seed < cells.size(); ++seed) {
      if (label[seed] >= 0) continue;
      label[seed] = labels;
      stack.assign(1, static_cast<int>(seed));
      while (!stack.empty()) {
        const IVec<Dim> here = cell_coordinates(cells[stack.back()], grid);
        stack.pop_back();
        for (int k = 0; k < ipow3(); ++k) {
          IVec<Dim> there;
          int rest = k, index = 0, stride = 1;
          bool inside = true;
          for (int d = 0; d < Dim; ++d) {
            there[d] = here[d] + rest % 3 - 1, rest /= 3;
            inside &= there[d] >= 0 && there[d] < grid.cells[d];
            index += there[d] * stride, stride *= grid.cells[d];
          }
          if (!inside) continue;
          const auto found = std::lower_bound(cells.begin(), cells.end(), index);
          if (found == cells.end() || *found != index) continue;
          const std::size_t j = static_cast<std::size_t>(found - cells.begin());
          if (label[j] < 0) label[j] = labels, stack.push_back(static_cast<int>(j));
        }
      }
      ++labels;
    }
    std::vector<std::vector<Candidate>> groups(labels);
    for (const Candidate& c : candidates_)
      groups[label[std::lower_bound(cells.begin(), cells.end(), c.cell) - cells.begin()]].push_back(c);
    return groups;
  }
  static constexpr int ipow3() { return Dim == 2 ? 9 : 27; }

  void report(const Simulation<Dim>& sim, const std::vector<Candidate>& region, bool energy_rise,
              EventLog& log, std::size_t first_event) {
    const Particles<Dim>& particles = sim.particles();
    const Grid<Dim>& grid = sim.grid();
    const std::int64_t step = sim.clock().step;
    IVec<Dim> lo = IVec<Dim>::Constant(std::numeric_limits<int>::max()), hi = IVec<Dim>::Constant(-1);
    for (const Candidate& c : region) {
      const IVec<Dim> cell = cell_coordinates(c.cell, grid);
      lo = lo.cwiseMin(cell), hi = hi.cwiseMax(cell);
    }
    // The same disturbance seen again (a margin of two cells): not a new kick.
    std::erase_if(reported_, [&](const Reported& r) { return step - r.step > spec_.refractory_steps; });
    for (const Reported& r : reported_) {
      if (((lo.array() - 2) <= r.hi.array()).all() && ((hi.array() + 2) >= r.lo.array()).all()) return;
    }

    double max_acceleration = 0.0, max_speed = 0.0, mean_quiet = 0.0, max_quiet = 0.0;
    double peak_grad_v = 0.0, settled_grad_v = 0.0, peak_condition = 1.0, hallmark_acceleration = 0.0;
    const double quiet_speed = spec_.quiet_speed_fraction * scales_.free_fall_speed;
    std::int64_t peak_grad_v_step = 0;
    Vec<Dim> centroid = Vec<Dim>::Zero(), box_lo = Vec<Dim>::Constant(1e300),
             box_hi = Vec<Dim>::Constant(-1e300);
    std::vector<std::uint32_t> ids;
    for (const Candidate& c : region) {
      const std::uint32_t id = particles.id[c.particle];
      const Vec<Dim>& x = particles.position[c.particle];
      ids.push_back(id);
      const std::size_t p = c.particle;
      max_acceleration = std::max(max_acceleration, c.acceleration);
      max_speed = std::max(max_speed, particles.velocity[p].norm());
      mean_quiet += c.recent_speed;
      max_quiet = std::max(max_quiet, c.recent_speed);
      if (scan_.peak_grad_v[p] > peak_grad_v)
        peak_grad_v = static_cast<double>(scan_.peak_grad_v[p]), peak_grad_v_step = scan_.peak_grad_v_step[p];
      settled_grad_v = std::max(settled_grad_v, static_cast<double>(scan_.settled_peak_grad_v[p]));
      if (c.recent_speed < quiet_speed && scan_.settled_peak_grad_v[p] > spec_.deformed_grad_v)
        hallmark_acceleration = std::max(hallmark_acceleration, c.acceleration);
      if (scan_.tracks_condition())
        peak_condition = std::max(peak_condition, static_cast<double>(scan_.peak_condition[p]));
      if (x.allFinite()) centroid += x, box_lo = box_lo.cwiseMin(x), box_hi = box_hi.cwiseMax(x);
    }
    std::sort(ids.begin(), ids.end());
    const double n = static_cast<double>(region.size());
    centroid /= n;
    mean_quiet /= n;
    const double v_ff = scales_.free_fall_speed;
    const bool quiet = mean_quiet < spec_.quiet_speed_fraction * v_ff;
    const bool deformed = settled_grad_v > spec_.deformed_grad_v;

    // Each trigger against its threshold; the strongest one gives the event its value and threshold.
    nlohmann::json triggers = nlohmann::json::array();
    double severity = 0.0, value = 0.0, threshold = 0.0;
    std::string primary;
    auto trigger = [&](const char* probe, const char* signal, double v, double limit) {
      triggers.push_back({{"probe", probe}, {"signal", signal}, {"value", v}, {"threshold", limit}});
      if (v / limit > severity) severity = v / limit, value = v, threshold = limit, primary = signal;
    };
    const double acceleration_g = max_acceleration / scales_.g;
    if (acceleration_g > spec_.strong_acceleration_g)
      trigger("motion", "acceleration_g", acceleration_g, spec_.strong_acceleration_g);
    else if (hallmark_acceleration / scales_.g > spec_.acceleration_g)
      trigger("motion", "quiet_deformed_acceleration_g", hallmark_acceleration / scales_.g,
              spec_.acceleration_g);
    if (max_speed > spec_.speed_factor * v_ff)
      trigger("motion", "speed_ratio", max_speed / v_ff, spec_.speed_factor);
    if (energy_rise) trigger("energy", "window_rise", energy_->rise(), energy_->rise_threshold());
    if (triggers.empty()) return;  // the candidates' signals did not survive as a region
    reported_.push_back({step, lo, hi});
    // Energy from nowhere, or a speed no fall in the box gives, is never an impact.
    const double sound_speed = region_sound_speed(sim, region);
    const double a_h = max_acceleration * grid.h;
    // The least closing speed u whose arrest, u max(u, c) / h, reaches the region's acceleration.
    const double arrest_speed = std::min(std::sqrt(a_h), a_h / sound_speed);
    const bool may_be_impact =
        spec_.explain_impacts && !energy_rise && max_speed <= spec_.speed_factor * v_ff;
    const Arrival arrival = may_be_impact ? fastest_arrival(sim, region, arrest_speed) : Arrival{};
    const bool impact = may_be_impact && arrival.closing_speed >= arrest_speed &&
                        max_speed <= max_quiet + arrival.closing_speed;
    const double arrest_g =
        arrival.closing_speed * std::max(arrival.closing_speed, sound_speed) / grid.h / scales_.g;
    nlohmann::json concurrent = nlohmann::json::array();
    for (std::size_t k = first_event; k < log.size(); ++k) {
      const Event& other = log.events()[k];
      concurrent.push_back({{"probe", other.probe},
                            {"signal", other.signal},
                            {"value", other.value},
                            {"threshold", other.threshold}});
    }

    constexpr std::size_t kListed = 64;  // ids and cells listed in full up to this many
    nlohmann::json cells = nlohmann::json::array();
    for (const Candidate& c : region) {
      if (cells.size() == kListed) break;
      const nlohmann::json cell = index_json<Dim>(cell_coordinates(c.cell, grid));
      if (cells.empty() || cells.back() != cell) cells.push_back(cell);
    }
    Event e = event_at(StepPoint::end_of_step, sim, "kick_detector", impact ? "impact" : "kick");
    e.level = impact ? "warning" : "kick";
    e.severity = severity;
    e.value = value;
    e.threshold = threshold;
    e.where = {{"particle_count", region.size()},
               {"particle_ids",
                std::vector<std::uint32_t>(ids.begin(), ids.begin() + std::min(ids.size(), kListed))},
               {"cells", cells},
               {"cell_box", {{"min", index_json<Dim>(lo)}, {"max", index_json<Dim>(hi)}}},
               {"box", {{"min", position_json<Dim>(box_lo)}, {"max", position_json<Dim>(box_hi)}}},
               {"centroid", position_json<Dim>(centroid)}};
    e.details = {{"primary_trigger", primary},
                 {"triggers", triggers},
                 {"max_acceleration_g", acceleration_g},
                 {"concurrent_events", concurrent},
                 {"max_speed", max_speed},
                 {"history",
                  {{"quiet_window_steps", spec_.quiet_window_steps},
                   {"mean_recent_speed", mean_quiet},
                   {"max_recent_speed", max_quiet},
                   {"quiet", quiet},
                   {"peak_grad_v", peak_grad_v},
                   {"peak_grad_v_step", peak_grad_v_step},
                   {"earlier_peak_grad_v", settled_grad_v},
                   {"deformed_earlier", deformed}}},
                 {"hallmark", quiet && deformed}};
    if (scan_.tracks_condition()) e.details["history"]["peak_cond_F"] = peak_condition;
    if (impact) {
      e.details["hallmark"] = false;
      e.details["impact"] = {{"arriving_particle_id", particles.id[arrival.arriving]},
                             {"hit_particle_id", particles.id[arrival.hit]},
                             {"closing_speed", arrival.closing_speed},
                             {"distance", arrival.distance},
                             {"sound_speed", sound_speed},
                             {"arrest_acceleration_g", arrest_g}};
    }
    const std::string what =
        impact ? fmt::format(
                     "impact, not a kick: particle {} arrives at {:.3g} m/s from {:.3g} m ({:.3g} g when "
                     "stopped within a cell, sound speed {:.3g} m/s); ",
                     particles.id[arrival.arriving], arrival.closing_speed, arrival.distance, arrest_g,
                     sound_speed)
               : std::string(quiet && deformed ? "kick with the hallmark " : "kick ");
    e.message = fmt::format(
        "{}({} {:.3g} > {:.3g}): {} particle(s) around ({}) at up to {:.3g} g and {:.3g} m/s; {} before (RMS "
        "speed {:.2g} m/s), peak |grad v| {:.3g} 1/s at step {}",
        what, primary, value, threshold, region.size(),
        fmt::format("{:.3f}", fmt::join(centroid.data(), centroid.data() + Dim, ", ")), acceleration_g,
        max_speed, quiet ? "quiet" : "moving", mean_quiet, peak_grad_v, peak_grad_v_step);
    log.emit(std::move(e));
    if (!impact) ++kicks_;
  }

  ProbesSpec::Kick spec_;
  SceneScales scales_;
  const ParticleScan<Dim>& scan_;
  const EnergyProbe<Dim>* energy_;
  std::vector<Candidate> candidates_;
  std::vector<double> jumps_;
  std::vector<Reported> reported_;
  int kicks_ = 0;
};

}  // namespace ks
