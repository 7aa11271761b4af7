#pragma once
// Whole-state measures after every step: energies, J range, speeds, the signal speed that sets the next
// time step, and the first sign of a blow-up. Reduced over fixed chunks of particles combined in chunk
// order, so the sums are bit-identical for any thread count. The same pass can give each particle's
// V sigma for the next step's forces: the EOS is then evaluated once per particle and step, not twice.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "engine/executor/parallel_region.h"
#include "engine/executor/shares.h"
#include "engine/materials/bulk_viscosity.h"
#include "engine/materials/fluid.h"
#include "engine/materials/newtonian_viscosity.h"
#include "engine/state/particles.h"
#include "engine/state/state_hash.h"

namespace ks {

struct StateMeasures {
  double kinetic_energy = 0.0;        // sum 1/2 m |v|^2, J per m thickness in 2D
  double gravitational_energy = 0.0;  // sum -m g . x
  double stored_energy = 0.0;         // sum V0 W(J)
  double dissipation_rate = 0.0;      // sum V (2 mu |dev D|^2 + mu_b tr(D)^2), W
  double min_J = 0.0, max_J = 0.0;
  double max_speed = 0.0;                   // m/s
  double max_signal_speed_tangent = 0.0;    // max (sqrt(K_t / rho) + |v|)
  double max_signal_speed_initial_K = 0.0;  // max (sqrt(K / rho) + |v|), the old rule (only when it sets dt)
  // The highest particle's height above the domain's lowest point along gravity, m (0 without gravity):
  // the water's depth D of the implicit integrator's gravity-wave limit (stages/time_step.h).
  double max_height = 0.0;
  // The first particle (lowest index) that makes the state unusable (non-finite, outside the domain) or,
  // when none does, the first inverted one (J <= 0); empty reason when none.
  std::string blow_up_reason;
  std::int64_t blow_up_particle_id = -1;
  bool state_unusable = false;  // non-finite or outside the domain: no step can follow

  double total_energy() const { return kinetic_energy + gravitational_energy + stored_energy; }
};

struct MeasureInputs {
  double rho0, viscosity;
  double bulk_alpha_h;  // alpha h of the artificial bulk viscosity, 0 = off
  double K;
  bool initial_K_signal;  // whether the dt rule needs the old sqrt(K / rho) signal speed
  bool pressure_in_stress =
      true;  // whether V sigma takes the EOS's pressure (not for the implicit integrator)
};

// The measures of the particles in one parallel pass over fixed chunks of them, in three parts so that the
// pass can share a parallel region: prepare() before it (serial), by_team() by every thread of it,
// result() after it (serial, the chunks combined in order). `volume_stress`, when given, receives V_p
// sigma_p (engine/materials/fluid.h) with P = P(J); `state_digests`, when given (prepared for these
// particles), gets each of its blocks digested by the thread that passes the block's last chunk.
template <int Dim, class Eos>
class MeasurePass {
 public:
  static constexpr int chunk = 64;  // fixed, for sums that do not depend on the thread count
  static constexpr int chunks_per_hash_block = static_cast<int>(hash_block_particles) / chunk;
  static_assert(hash_block_particles % chunk == 0, "a state hash block is whole chunks");

  void prepare(const Particles<Dim>& particles, std::span<const std::ptrdiff_t> particle_bounds,
               std::vector<Mat<Dim>>* volume_stress) {
    n_ = static_cast<int>(particles.size());
    const int chunks = (n_ + chunk - 1) / chunk;
    partials_.assign(chunks, Partial{});
    if (volume_stress) volume_stress->resize(particles.size());
    // The threads' shares of the chunks: those of the particles, to the nearest chunk.
    std::vector<std::ptrdiff_t> chunk_bounds = Shares::bounds_of(n_, particle_bounds);
    for (std::ptrdiff_t& bound : chunk_bounds)
      bound = std::min<std::ptrdiff_t>(chunks, (bound + chunk / 2) / chunk);
    chunk_bounds.back() = chunks;
    shares_.emplace(std::move(chunk_bounds));
  }

  void by_team(const Particles<Dim>& particles, const Eos& eos, const MeasureInputs& in,
               const Vec<Dim>& gravity, const Vec<Dim>& domain_size, std::vector<Mat<Dim>>* volume_stress,
               StateHashTree<Dim>* state_digests = nullptr) {
    const int n = n_, chunks = static_cast<int>(partials_.size());
    const bool has_L = !particles.velocity_gradient.empty();
    const bool viscous = has_L && in.viscosity > 0.0;
    const bool bulk_viscous = has_L && in.bulk_alpha_h > 0.0;
    // The height along -g of x above the domain's lowest corner: up . x plus the origin's height above
    // that corner, sum_d max(0, -up_d L_d).
    const double g = gravity.norm();
    const Vec<Dim> up = g > 0.0 ? Vec<Dim>(-gravity / g) : Vec<Dim>::Zero();
    const double origin_height = (-up).cwiseProduct(domain_size).cwiseMax(0.0).sum();
    shares_->run(1, [&](std::ptrdiff_t chunk_index, std::ptrdiff_t) {
      const int c = static_cast<int>(chunk_index);
      Partial s;  // a local: the stress stores could alias partials_[c] and keep every sum in memory
      for (int p = c * chunk; p < std::min(n, (c + 1) * chunk); ++p) {
        const Vec<Dim>& x = particles.position[p];
        const Vec<Dim>& v = particles.velocity[p];
        const double J = particles.J[p], m = particles.mass[p], V0 = particles.reference_volume[p];
        if (s.bad < 0) {
          if (!x.allFinite() || !v.allFinite() || !std::isfinite(J)) {
            s.bad = p, s.reason = "non-finite position, velocity or J";
          } else if ((x.array() < 0.0).any() || (x.array() > domain_size.array()).any()) {
            s.bad = p, s.reason = "particle left the domain";
          }
        }
        if (s.inverted < 0 && J <= 0.0) s.inverted = p;
        const double speed = v.norm();
        s.kinetic += 0.5 * m * v.squaredNorm();
        s.gravitational -= m * gravity.dot(x);
        s.min_J = std::min(s.min_J, J);
        s.max_J = std::max(s.max_J, J);
        s.max_speed = std::max(s.max_speed, speed);
        s.max_height = std::max(s.max_height, up.dot(x) + origin_height);
        // J <= 0 ends the run, but the state is still measured (and its stress formed) as it is.
        const auto eos_point = eos.evaluate(J);
        const double mu_b = bulk_viscous ? bulk_viscosity_coefficient(in.bulk_alpha_h, in.rho0, J,
                                                                      eos_point.tangent_bulk_modulus)
                                         : 0.0;
        if (J > 0.0) {
          s.stored += V0 * eos_point.stored_energy;
          // c^2 = K_t / rho with rho = rho0 / J; the old rule takes K in place of K_t.
          const double J_over_rho0 = J / in.rho0;
          s.max_tangent =
              std::max(s.max_tangent, std::sqrt(eos_point.tangent_bulk_modulus * J_over_rho0) + speed);
          if (in.initial_K_signal)
            s.max_initial = std::max(s.max_initial, std::sqrt(in.K * J_over_rho0) + speed);
          if (bulk_viscous)
            s.dissipation += J * V0 * bulk_viscous_dissipation_rate(particles.velocity_gradient[p], mu_b);
        }
        if (volume_stress)
          (*volume_stress)[p] = fluid_volume_stress<Dim>(
              in.pressure_in_stress ? eos_point.pressure : 0.0, J, V0,
              has_L ? &particles.velocity_gradient[p] : nullptr, viscous ? in.viscosity : 0.0, mu_b);
        if (viscous)
          s.dissipation += J * V0 * viscous_dissipation_rate(particles.velocity_gradient[p], in.viscosity);
      }
      partials_[c] = s;
      if (state_digests && ((c + 1) % chunks_per_hash_block == 0 || c + 1 == chunks))
        state_digests->digest_block(c / chunks_per_hash_block);
    });
  }

  StateMeasures result(const Particles<Dim>& particles) const {
    StateMeasures out;
    out.min_J = std::numeric_limits<double>::infinity();
    out.max_J = -std::numeric_limits<double>::infinity();
    for (const Partial& s : partials_) {
      out.kinetic_energy += s.kinetic;
      out.gravitational_energy += s.gravitational;
      out.stored_energy += s.stored;
      out.dissipation_rate += s.dissipation;
      out.min_J = std::min(out.min_J, s.min_J);
      out.max_J = std::max(out.max_J, s.max_J);
      out.max_speed = std::max(out.max_speed, s.max_speed);
      out.max_height = std::max(out.max_height, s.max_height);
      out.max_signal_speed_tangent = std::max(out.max_signal_speed_tangent, s.max_tangent);
      out.max_signal_speed_initial_K = std::max(out.max_signal_speed_initial_K, s.max_initial);
      if (s.bad >= 0 && !out.state_unusable) {
        out.blow_up_reason = s.reason;
        out.blow_up_particle_id = particles.id[s.bad];
        out.state_unusable = true;
      }
      if (s.inverted >= 0 && out.blow_up_reason.empty()) {
        out.blow_up_reason = "J <= 0";
        out.blow_up_particle_id = particles.id[s.inverted];
      }
    }
    return out;
  }

 private:
  struct Partial {
    double kinetic = 0, gravitational = 0, stored = 0, dissipation = 0;
    double min_J = std::numeric_limits<double>::infinity(), max_J = -std::numeric_limits<double>::infinity();
    double max_speed = 0, max_tangent = 0, max_initial = 0, max_height = 0;
    int bad = -1, inverted = -1;
    const char* reason = "";
  };
  int n_ = 0;
  std::vector<Partial> partials_;
  std::optional<Shares> shares_;
};

// The whole pass in a parallel region of its own.
template <int Dim, class Eos>
StateMeasures measure_state(const Particles<Dim>& particles, const Eos& eos, const MeasureInputs& in,
                            const Vec<Dim>& gravity, const Vec<Dim>& domain_size,
                            std::vector<Mat<Dim>>* volume_stress = nullptr,
                            std::span<const std::ptrdiff_t> particle_bounds = {}) {
  MeasurePass<Dim, Eos> pass;
  pass.prepare(particles, particle_bounds, volume_stress);
  parallel_region([&] { pass.by_team(particles, eos, in, gravity, domain_size, volume_stress); });
  return pass.result(particles);
}

}  // namespace ks
