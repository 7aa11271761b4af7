#pragma once
// The definitions of Simulation<Dim>, instantiated once per dimension in simulation_2d.cpp and
// simulation_3d.cpp (two translation units, so the two builds run in parallel).
#include <algorithm>
#include <cmath>
#include <tuple>
#include <type_traits>

#include "engine/boundary/symmetry_planes.h"
#include "engine/executor/cross_core.h"
#include "engine/core/errors.h"
#include "engine/state/state_hash.h"
#include "engine/simulation/simulation.h"
#include "engine/transfers/g2p.h"
#include "engine/transfers/p2g.h"

namespace ks {

namespace detail {

template <int Dim>
Vec<Dim> to_vec(const std::vector<double>& values) {
  Vec<Dim> v;
  for (int d = 0; d < Dim; ++d) v[d] = values[d];
  return v;
}

inline AnyKernel make_kernel(KernelKind kind, int particles_per_cell) {
  switch (kind) {
    case KernelKind::linear:
      return LinearKernel{};
    case KernelKind::gimp:
      return GimpKernel{0.5 / particles_per_cell};
    case KernelKind::bspline2:
      return QuadraticBSplineKernel{};
    case KernelKind::bspline3:
      return CubicBSplineKernel{};
  }
  return QuadraticBSplineKernel{};
}

inline VelocityRule velocity_rule(TransferKind transfer) {
  switch (transfer) {
    case TransferKind::pic:
      return VelocityRule::pic;
    case TransferKind::apic:
      return VelocityRule::apic;
    default:
      return VelocityRule::flip_family;
  }
}

// Calls f(rule constant, deformation constant) with compile-time values of the runtime choices; only
// the choices a G2P stage uses are dispatched, so unused combinations are never instantiated.
template <bool ByRule, bool ByDeformation, class F>
void with_g2p_rules(VelocityRule rule, DeformationKind deformation, F&& f) {
  auto by_deformation = [&](auto rule_constant) {
    if constexpr (ByDeformation) {
      switch (deformation) {
        case DeformationKind::J:
          return f(rule_constant, std::integral_constant<DeformationKind, DeformationKind::J>{});
        case DeformationKind::F:
          return f(rule_constant, std::integral_constant<DeformationKind, DeformationKind::F>{});
        case DeformationKind::F_exp2:
          return f(rule_constant, std::integral_constant<DeformationKind, DeformationKind::F_exp2>{});
      }
    } else {
      f(rule_constant, std::integral_constant<DeformationKind, DeformationKind::J>{});
    }
  };
  if constexpr (ByRule) {
    switch (rule) {
      case VelocityRule::pic:
        return by_deformation(std::integral_constant<VelocityRule, VelocityRule::pic>{});
      case VelocityRule::flip_family:
        return by_deformation(std::integral_constant<VelocityRule, VelocityRule::flip_family>{});
      case VelocityRule::apic:
        return by_deformation(std::integral_constant<VelocityRule, VelocityRule::apic>{});
    }
  } else {
    by_deformation(std::integral_constant<VelocityRule, VelocityRule::pic>{});
  }
}

// std::tie(x) when Take, else an empty tuple (to pass on a compile-time selection of arguments).
template <bool Take, class T>
auto tie_if(T& x) {
  if constexpr (Take)
    return std::tie(x);
  else
    return std::tuple<>();
}

template <int Dim, class Kernel, G2PParts Parts>
void run_g2p(const Kernel& kernel, VelocityRule rule, DeformationKind deformation,
             const G2PFields<Dim>& fields, double dt, const Grid<Dim>& grid, Particles<Dim>& particles) {
  with_g2p_rules<Parts.velocity, Parts.deformation>(rule, deformation, [&](auto r, auto d) {
    g2p<Dim, Kernel, decltype(r)::value, decltype(d)::value, Parts>(kernel, fields, dt, grid, particles);
  });
}

}  // namespace detail

template <int Dim>
Simulation<Dim>::Simulation(const Scene& scene)
    : scene_(scene),
      kernel_(detail::make_kernel(scene.solver.kernel, scene.bodies.front().particles_per_cell)),
      eos_(make_eos(scene.materials.at(scene.bodies.front().material_index))),
      gravity_(detail::to_vec<Dim>(scene.gravity)),
      domain_size_(detail::to_vec<Dim>(scene.domain_size)),
      grid_(scene.cell_size, (detail::to_vec<Dim>(scene.domain_size) / scene.cell_size)
                                 .array()
                                 .round()
                                 .template cast<int>()
                                 .matrix()),
      bins_(grid_) {
  if (scene.dimension != Dim)
    throw SceneError("domain.size", std::to_string(Dim) + " entries", std::to_string(scene.dimension));
  material_ = scene.materials.at(scene.bodies.front().material_index);
  for (std::size_t b = 1; b < scene.bodies.size(); ++b)
    if (scene.bodies[b].material_index != scene.bodies.front().material_index)
      throw SceneError("bodies[" + std::to_string(b) + "].material",
                       "the material of bodies[0] (one fluid per scene)",
                       "\"" + scene.bodies[b].material + "\"");

  const double h = scene.cell_size;
  min_acceleration_mass_ = scene.solver.small_mass_fraction * material_.density * std::pow(h, Dim);

  // Fill every body box at spacing h/ppc, starting half a spacing in (the cell quarter points for ppc 2).
  const double g = gravity_.norm();
  for (const BodySpec& body : scene.bodies) {
    const double spacing = h / body.particles_per_cell;
    const Vec<Dim> lo = detail::to_vec<Dim>(body.min), hi = detail::to_vec<Dim>(body.max);
    IVec<Dim> count;
    for (int d = 0; d < Dim; ++d) count[d] = static_cast<int>(std::floor((hi[d] - lo[d]) / spacing + 1e-9));
    const int total = count.prod();
    for (int k = 0; k < total; ++k) {
      Vec<Dim> x;
      int rest = k;
      for (int d = 0; d < Dim; ++d) {
        x[d] = lo[d] + (rest % count[d] + 0.5) * spacing;
        rest /= count[d];
      }
      // Hydrostatic start: J from the weight of the column above (free surface at the body's top),
      // current volume spacing^d, so that rho = rho0 / J.
      double J = 1.0;
      if (body.initial_state == InitialState::hydrostatic) {
        const double depth = hi[Dim - 1] - x[Dim - 1];
        J = std::visit([&](const auto& eos) { return eos.hydrostatic_J(material_.density * g * depth); },
                       eos_);
      }
      const double volume0 = std::pow(spacing, Dim) / J;
      particles_.position.push_back(x);
      particles_.velocity.push_back(Vec<Dim>::Zero());
      particles_.mass.push_back(material_.density * volume0);
      particles_.reference_volume.push_back(volume0);
      particles_.J.push_back(J);
      particles_.id.push_back(static_cast<std::uint32_t>(particles_.id.size()));
    }
  }
  const std::size_t n = particles_.size();
  if (scene.solver.transfer == TransferKind::apic) particles_.affine.assign(n, Mat<Dim>::Zero());
  if (material_.viscosity > 0.0 || scene.solver.bulk_viscosity > 0.0)
    particles_.velocity_gradient.assign(n, Mat<Dim>::Zero());
  if (scene.solver.deformation != DeformationKind::J) {
    particles_.deformation_gradient.resize(n);
    for (std::size_t p = 0; p < n; ++p)
      particles_.deformation_gradient[p] = std::pow(particles_.J[p], 1.0 / Dim) * Mat<Dim>::Identity();
  }

  volume_stress_.resize(n);
  // USF forms the stress after its own deformation update, pressure smoothing from the smoothed pressure;
  // the others take it as the step finds the state, which the measures' pass has just evaluated.
  stress_with_measures_ = scene.solver.scheme != SchemeKind::usf &&
                          scene.solver.stabilization != StabilizationKind::pressure_smoothing;
  const bool needs_aux = scene.solver.scheme == SchemeKind::musl ||
                         scene.solver.transfer == TransferKind::blend ||
                         scene.solver.transfer == TransferKind::xpic;
  if (needs_aux) grid_.velocity_aux.assign(grid_.node_count(), Vec<Dim>::Zero());
  if (scene.solver.stabilization == StabilizationKind::pressure_smoothing) {
    grid_.scalar.assign(grid_.node_count(), 0.0);
    pressure_.resize(n);
    smoothed_pressure_.resize(n);
  }
  if (scene.solver.stabilization == StabilizationKind::cell_J)
    cell_averaged_J_ = std::make_unique<CellAveragedJ<Dim>>(grid_);
  if (scene.solver.packing_correction > 0.0)
    packing_correction_ = std::make_unique<PackingCorrection<Dim>>(grid_, scene.solver.packing_correction,
                                                                   scene.solver.packing_fill_gaps);
  if (scene.solver.transfer == TransferKind::xpic && scene.solver.xpic_order > 1) {
    xpic_particle_.resize(n);
    xpic_previous_.assign(grid_.node_count(), Vec<Dim>::Zero());
    xpic_next_.assign(grid_.node_count(), Vec<Dim>::Zero());
  }
  refresh_measures();
}

template <int Dim>
void Simulation<Dim>::set_observer(StageObserver<Dim>* observer, const ObservedFields& fields) {
  observer_ = observer;
  const std::size_t n = particles_.size();
  if (fields.deformation_gradient && particles_.deformation_gradient.empty() &&
      particles_.observed_deformation_gradient.empty()) {
    particles_.observed_deformation_gradient.resize(n);
    for (std::size_t p = 0; p < n; ++p)
      particles_.observed_deformation_gradient[p] =
          std::pow(particles_.J[p], 1.0 / Dim) * Mat<Dim>::Identity();
  }
  if (fields.velocity_gradient && particles_.velocity_gradient.empty())
    particles_.observed_velocity_gradient.assign(n, Mat<Dim>::Zero());
}

template <int Dim>
void Simulation<Dim>::restore(Particles<Dim> particles, const Clock& clock, double dissipated_energy,
                              std::uint64_t resorts) {
  if (particles.size() != particles_.size())
    throw SceneError("checkpoint", std::to_string(particles_.size()) + " particles (this scene's)",
                     std::to_string(particles.size()));
  const bool same_arrays = particles.affine.empty() == particles_.affine.empty() &&
                           particles.velocity_gradient.empty() == particles_.velocity_gradient.empty() &&
                           particles.deformation_gradient.empty() == particles_.deformation_gradient.empty();
  if (!same_arrays)
    throw SceneError("checkpoint", "the particle arrays this scene's solver keeps", "a different set");
  particles_ = std::move(particles);
  clock_ = clock;
  dissipated_energy_ = dissipated_energy;
  resorts_ = resorts;
  refresh_measures();
}

template <int Dim>
std::vector<std::string> Simulation<Dim>::conform(Particles<Dim>& particles) const {
  std::vector<std::string> changes;
  const std::size_t n = particles.size();
  // `observed`: what probes tracked of the same field, which is better than any default.
  auto match = [&](std::vector<Mat<Dim>>& array, std::vector<Mat<Dim>>* observed, bool needed,
                   const std::string& name, const std::string& default_name, auto&& fill) {
    if (needed && array.empty()) {
      if (observed && observed->size() == n) {
        array = std::move(*observed);
        observed->clear();
        changes.push_back(name + ": added, from the observed one");
      } else {
        array.resize(n);
        for (std::size_t p = 0; p < n; ++p) array[p] = fill(p);
        changes.push_back(name + ": added, " + default_name);
      }
    } else if (!needed && !array.empty()) {
      array.clear();
      array.shrink_to_fit();
      changes.push_back(name + ": dropped");
    }
  };
  match(particles.affine, nullptr, !particles_.affine.empty(), "affine", "zero (the PIC-like state)",
        [](std::size_t) { return Mat<Dim>::Zero(); });
  match(particles.velocity_gradient, &particles.observed_velocity_gradient,
        !particles_.velocity_gradient.empty(), "velocity_gradient", "zero",
        [](std::size_t) { return Mat<Dim>::Zero(); });
  match(particles.deformation_gradient, &particles.observed_deformation_gradient,
        !particles_.deformation_gradient.empty(), "deformation_gradient", "J^(1/d) I",
        [&](std::size_t p) { return Mat<Dim>(std::pow(particles.J[p], 1.0 / Dim) * Mat<Dim>::Identity()); });
  return changes;
}

// Where the deformation stage of a G2P writes L (viscosity, observers) and the observed F.
template <int Dim>
void Simulation<Dim>::attach_deformation_outputs(G2PFields<Dim>& fields) {
  if (!particles_.velocity_gradient.empty())
    fields.velocity_gradient = &particles_.velocity_gradient;
  else if (!particles_.observed_velocity_gradient.empty())
    fields.velocity_gradient = &particles_.observed_velocity_gradient;
  if (!particles_.observed_deformation_gradient.empty())
    fields.observed_F = &particles_.observed_deformation_gradient;
}

template <int Dim>
double Simulation<Dim>::regular_time_step() const {
  double dt;
  if (scene_.solver.fixed_dt) {
    dt = *scene_.solver.fixed_dt;
  } else {
    const double signal = scene_.solver.wave_speed == WaveSpeedKind::tangent
                              ? measures_.max_signal_speed_tangent
                              : measures_.max_signal_speed_initial_K;
    dt = scene_.solver.cfl * grid_.h / signal;
    if (material_.viscosity > 0.0)  // explicit diffusion limit rho h^2 / (2 d mu)
      dt = std::min(dt, material_.density * grid_.h * grid_.h / (2.0 * Dim * material_.viscosity));
    if (scene_.solver.bulk_viscosity > 0.0)  // its diffusivity alpha c_t h (materials/bulk_viscosity.h)
      dt = std::min(
          dt, grid_.h / (2.0 * Dim * scene_.solver.bulk_viscosity * measures_.max_signal_speed_tangent));
  }
  return dt;
}

template <int Dim>
double Simulation<Dim>::time_step_for_next() const {
  const double dt = regular_time_step();
  // No step much shorter than the others: a sliver of a last step would divide the transfer's own O(1)
  // velocity change by a tiny dt, and the probes would read it as a huge acceleration (a false kick at
  // the end time). When less than two steps remain, the last two share what is left.
  const double remaining = scene_.end_time - clock_.time;
  if (remaining <= dt) return remaining;
  return remaining < 2.0 * dt ? 0.5 * remaining : dt;
}

template <int Dim>
void Simulation<Dim>::step() {
  // Where the host has put the cores decides how the threads share work (core/shares.h). It moves them
  // every few minutes; a look costs ~30 us, about 1e-4 of the steps between looks.
  constexpr std::int64_t steps_between_core_looks = 1024;
  if (clock_.step % steps_between_core_looks == 0) refresh_cross_core_verdict();
  const double dt = time_step_for_next();
  step_dt_ = dt;
  cut_for_end_time_ = dt != regular_time_step();
  effective_cfl_ = dt * measures_.max_signal_speed_tangent / grid_.h;
  bins_.build(particles_.position, grid_);
  if (clock_.step % scene_.solver.sort_interval == 0) {
    if (volume_stress_current_)
      particles_.permute(bins_.order(), volume_stress_);  // V sigma along: cheaper than forming it again
    else
      particles_.permute(bins_.order());
    ++resorts_;
    bins_.reset_order_to_identity();
  }
  std::visit(
      [&](const auto& kernel) {
        if (packing_correction_) packing_correction_->measure(kernel, particles_, bins_, grid_);
        advance(kernel, dt);
        if (packing_correction_) packing_correction_->shift(kernel, effective_cfl_, bins_, grid_, particles_);
      },
      kernel_);
  // delta-SPH's diffusion number D dt / h^2 with D = delta h c: delta times the step's CFL number, held
  // under the explicit limit 1 / (2 d).
  if (cell_averaged_J_)
    std::visit(
        [&](const auto& eos) {
          cell_averaged_J_->apply(
              grid_, particles_,
              std::min(scene_.solver.cell_J_diffusion * std::min(effective_cfl_, 1.0), 0.5 / Dim),
              material_.density * gravity_, [&](double J) { return 1.0 / eos.tangent_bulk_modulus(J); });
        },
        eos_);
  notify(Stage::after_g2p);
  clock_.time += dt;
  clock_.last_dt = dt;
  ++clock_.step;
  refresh_measures(/*clearing_touched_nodes=*/true);
  dissipated_energy_ += dt * measures_.dissipation_rate;
  notify(Stage::end_of_step);
}

// The explicit MPM step. USL: stresses from the state at the start of the step, deformation from the
// updated grid velocity. USF: deformation and stress from the momentum-based grid velocity first.
// MUSL: as USL, but the deformation comes from the updated particle velocities mapped back to the grid.
template <int Dim>
template <class Kernel>
void Simulation<Dim>::advance(const Kernel& kernel, double dt) {
  const SolverSpec& solver = scene_.solver;
  const VelocityRule rule = detail::velocity_rule(solver.transfer);
  switch (solver.scheme) {
    case SchemeKind::usl: {
      scatter_mass_momentum_and_force(
          kernel, [&](TeamBarrier& barrier) { compute_grid_velocity_and_apply_forces_by_team(dt, barrier); });
      notify(Stage::after_p2g);
      notify(Stage::after_grid_update);
      G2PFields<Dim> fields = transfer_fields(kernel);
      fields.deformation = &grid_.velocity_new;
      detail::run_g2p<Dim, Kernel, G2PParts{true, true, true}>(kernel, rule, solver.deformation, fields, dt,
                                                               grid_, particles_);
      break;
    }
    case SchemeKind::usf: {
      scatter<P2GFields{true, true, false}>(kernel);
      compute_grid_velocity();
      G2PFields<Dim> strain_fields;
      strain_fields.deformation = &grid_.velocity;
      strain_fields.particle_bounds = bins_.particle_bounds();
      attach_deformation_outputs(strain_fields);
      detail::run_g2p<Dim, Kernel, G2PParts{false, false, true}>(kernel, rule, solver.deformation,
                                                                 strain_fields, dt, grid_, particles_);
      if (solver.stabilization == StabilizationKind::pressure_smoothing) smooth_pressure(kernel);
      compute_volume_stress();
      scatter<P2GFields{false, false, true}>(kernel);
      notify(Stage::after_p2g);
      apply_grid_forces(dt);
      notify(Stage::after_grid_update);
      detail::run_g2p<Dim, Kernel, G2PParts{true, true, false}>(
          kernel, rule, solver.deformation, transfer_fields(kernel), dt, grid_, particles_);
      break;
    }
    case SchemeKind::musl: {
      scatter_mass_momentum_and_force(
          kernel, [&](TeamBarrier& barrier) { compute_grid_velocity_and_apply_forces_by_team(dt, barrier); });
      notify(Stage::after_p2g);
      notify(Stage::after_grid_update);
      G2PFields<Dim> fields = transfer_fields(kernel);
      detail::run_g2p<Dim, Kernel, G2PParts{true, false, false}>(kernel, rule, solver.deformation, fields, dt,
                                                                 grid_, particles_);
      // Remap: the updated particle momenta, at the positions of the start of the step.
      bins_.for_each_active_node(grid_, [&](int i) { grid_.momentum[i].setZero(); });
      scatter<P2GFields{false, true, false}>(kernel);
      bins_.for_each_active_node(grid_, [&](int i) {
        const double m = grid_.mass[i];
        grid_.velocity_aux[i] = m > 0.0 ? Vec<Dim>(grid_.momentum[i] / m) : Vec<Dim>::Zero();
      });
      mirror_into_ghosts(grid_, bins_, grid_.velocity_aux);
      fields.deformation = &grid_.velocity_aux;
      detail::run_g2p<Dim, Kernel, G2PParts{false, true, true}>(kernel, rule, solver.deformation, fields, dt,
                                                                grid_, particles_);
      break;
    }
  }
}

// P2G of the fields named, with APIC's affine momentum when the transfer is APIC, then the walls' fold,
// then the team job `after_fold`, all in one parallel region (core/team_barrier.h).
template <int Dim>
template <P2GFields Fields, class Kernel, class AfterFold>
void Simulation<Dim>::scatter(const Kernel& kernel, AfterFold&& after_fold) {
  // The scattered fields folded in one pass.
  const auto fold = [&](TeamBarrier& barrier) {
    std::apply([&](auto&... fields) { fold_into_domain_by_team(grid_, bins_, barrier, fields...); },
               std::tuple_cat(detail::tie_if<Fields.mass>(grid_.mass),
                              detail::tie_if<Fields.momentum>(grid_.momentum),
                              detail::tie_if<Fields.force>(grid_.force)));
    if constexpr (is_team_job<AfterFold>) {
      barrier.wait();
      after_fold(barrier);
    }
  };
  if (Fields.momentum && scene_.solver.transfer == TransferKind::apic)
    p2g<Dim, Kernel, Fields.momentum, Fields>(kernel, particles_, volume_stress_, gravity_, bins_, grid_,
                                              fold);
  else
    p2g<Dim, Kernel, false, Fields>(kernel, particles_, volume_stress_, gravity_, bins_, grid_, fold);
}

template <int Dim>
template <class Kernel, class AfterFold>
void Simulation<Dim>::scatter_mass_momentum_and_force(const Kernel& kernel, AfterFold&& after_fold) {
  if (scene_.solver.stabilization == StabilizationKind::pressure_smoothing) {
    scatter<P2GFields{true, true, false}>(kernel);
    smooth_pressure(kernel);
    compute_volume_stress();
    scatter<P2GFields{false, false, true}>(kernel, after_fold);
  } else {
    if (!volume_stress_current_) compute_volume_stress();
    scatter<P2GFields{true, true, true}>(kernel, after_fold);
  }
}

// Nodal pressure smoothing: P_i = sum_p w_ip m_p P_p / m_i, then P_p <- sum_i w_ip P_i (a projection of
// the pressure onto the nodal basis, which filters the cell-scale checkerboard).
template <int Dim>
template <class Kernel>
void Simulation<Dim>::smooth_pressure(const Kernel& kernel) {
  const int n = static_cast<int>(particles_.size());
  std::visit(
      [&](const auto& eos) {
#pragma omp parallel for schedule(static)
        for (int p = 0; p < n; ++p) pressure_[p] = eos.pressure(particles_.J[p]);
      },
      eos_);
  p2g_mass_weighted(kernel, particles_, pressure_, bins_, grid_, grid_.scalar);
  fold_into_domain(grid_, bins_, grid_.scalar);
  bins_.for_each_active_node(grid_, [&](int i) {
    const double m = grid_.mass[i];
    grid_.scalar[i] = m > 0.0 ? grid_.scalar[i] / m : 0.0;
  });
  mirror_into_ghosts(grid_, bins_, grid_.scalar);
  g2p_interpolate(kernel, grid_.scalar, grid_, particles_, bins_.particle_bounds(), smoothed_pressure_);
}

// V_p sigma_p (materials/fluid.h) from the current state, with the nodal-smoothed pressure when that is on.
template <int Dim>
void Simulation<Dim>::compute_volume_stress() {
  const int n = static_cast<int>(particles_.size());
  const bool smoothed = !smoothed_pressure_.empty();
  const double mu = material_.viscosity;
  const double alpha_h = scene_.solver.bulk_viscosity * grid_.h, rho0 = material_.density;
  const bool has_L = !particles_.velocity_gradient.empty();
  std::visit(
      [&](const auto& eos) {
#pragma omp parallel for schedule(static)
        for (int p = 0; p < n; ++p) {
          const double J = particles_.J[p];
          const double P = smoothed ? smoothed_pressure_[p] : eos.pressure(J);
          const double mu_b =
              alpha_h > 0.0 ? bulk_viscosity_coefficient(alpha_h, rho0, J, eos.tangent_bulk_modulus(J)) : 0.0;
          volume_stress_[p] =
              fluid_volume_stress<Dim>(P, J, particles_.reference_volume[p],
                                       has_L ? &particles_.velocity_gradient[p] : nullptr, mu, mu_b);
        }
      },
      eos_);
}

namespace detail {
// Grid velocity from momentum, v_i = p_i / m_i (never momentum integrated on its own).
template <int Dim>
Vec<Dim> velocity_from_momentum(const Vec<Dim>& momentum, double mass) {
  return mass > 0.0 ? Vec<Dim>(momentum / mass) : Vec<Dim>::Zero();
}
// v_i^{n+1} = v_i + dt f_i / m_i; a node lighter than small_mass_fraction of a full cell gets no
// acceleration (a_i = f_i / m_i explodes where m_i is tiny).
template <int Dim>
Vec<Dim> accelerated_velocity(const Vec<Dim>& velocity, const Vec<Dim>& force, double mass, double min_mass,
                              double dt) {
  return mass > 0.0 && mass >= min_mass ? Vec<Dim>(velocity + (dt / mass) * force) : velocity;
}
}  // namespace detail

template <int Dim>
void Simulation<Dim>::compute_grid_velocity() {
  bins_.for_each_active_node(grid_, [&](int i) {
    grid_.velocity[i] = detail::velocity_from_momentum(grid_.momentum[i], grid_.mass[i]);
  });
  mirror_into_ghosts(grid_, bins_, grid_.velocity);
}

template <int Dim>
void Simulation<Dim>::apply_grid_forces(double dt) {
  const double min_mass = min_acceleration_mass_;
  bins_.for_each_active_node(grid_, [&](int i) {
    grid_.velocity_new[i] =
        detail::accelerated_velocity(grid_.velocity[i], grid_.force[i], grid_.mass[i], min_mass, dt);
  });
  mirror_into_ghosts(grid_, bins_, grid_.velocity_new);
}

// Both of the above in one pass over the nodes, by every thread of the scatter's region (its own shares'
// nodes, then the walls' mirror a barrier later). The same numbers: the mirror only zeroes wall-normal
// components, which the second mirror zeroes again, and rewrites ghosts.
template <int Dim>
void Simulation<Dim>::compute_grid_velocity_and_apply_forces_by_team(double dt, TeamBarrier& barrier) {
  const double min_mass = min_acceleration_mass_;
  bins_.for_each_own_active_node(grid_, [&](int i) {
    const double m = grid_.mass[i];
    grid_.velocity[i] = detail::velocity_from_momentum(grid_.momentum[i], m);
    grid_.velocity_new[i] = detail::accelerated_velocity(grid_.velocity[i], grid_.force[i], m, min_mass, dt);
  });
  barrier.wait();
  mirror_into_ghosts_by_team(grid_, bins_, barrier, grid_.velocity, grid_.velocity_new);
}

// What the velocity update of the G2P reads (transfers/g2p.h): v^{n+1}, and for the FLIP family the
// weight a and the grid field d it subtracts (FLIP: v^n as it is; blend: a v^n; XPIC: v^n - v*).
template <int Dim>
template <class Kernel>
G2PFields<Dim> Simulation<Dim>::transfer_fields(const Kernel& kernel) {
  G2PFields<Dim> fields;
  fields.motion = &grid_.velocity_new;
  fields.particle_bounds = bins_.particle_bounds();
  attach_deformation_outputs(fields);
  switch (scene_.solver.transfer) {
    case TransferKind::flip:
      fields.subtract = &grid_.velocity;
      break;
    case TransferKind::blend: {
      const double a = scene_.solver.flip_fraction;
      bins_.for_each_active_node(grid_, [&](int i) { grid_.velocity_aux[i] = a * grid_.velocity[i]; });
      mirror_into_ghosts(grid_, bins_, grid_.velocity_aux);
      fields.subtract = &grid_.velocity_aux;
      fields.flip_weight = a;
      break;
    }
    case TransferKind::xpic:
      apply_xpic(kernel);
      fields.subtract = &grid_.velocity_aux;
      fields.flip_weight = 0.0;
      break;
    default:
      break;
  }
  return fields;
}

// XPIC(m), Hammerquist & Nairn 2017: v* = sum_{k=1}^m (-1)^(k+1) v^(k), v^(1) = m v^n,
// v^(k) = (m - k + 1)/k S+S v^(k-1), where S+S v = sum_p (m_p S_ip / m_i) sum_j S_jp v_j; d = v^n - v*.
template <int Dim>
template <class Kernel>
void Simulation<Dim>::apply_xpic(const Kernel& kernel) {
  const int m = scene_.solver.xpic_order;
  std::vector<Vec<Dim>>& v_star = grid_.velocity_aux;
  bins_.for_each_active_node(grid_, [&](int i) {
    v_star[i] = m * grid_.velocity[i];
    if (m > 1) xpic_previous_[i] = v_star[i];
  });
  double sign = -1.0;
  for (int k = 2; k <= m; ++k) {
    g2p_interpolate(kernel, xpic_previous_, grid_, particles_, bins_.particle_bounds(), xpic_particle_);
    bins_.for_each_active_node(grid_, [&](int i) { xpic_next_[i].setZero(); });
    p2g_mass_weighted(kernel, particles_, xpic_particle_, bins_, grid_, xpic_next_);
    fold_into_domain(grid_, bins_, xpic_next_);
    const double scale = static_cast<double>(m - k + 1) / k;
    bins_.for_each_active_node(grid_, [&](int i) {
      const double mass = grid_.mass[i];
      xpic_next_[i] = mass > 0.0 ? Vec<Dim>((scale / mass) * xpic_next_[i]) : Vec<Dim>::Zero();
      v_star[i] += sign * xpic_next_[i];
    });
    mirror_into_ghosts(grid_, bins_, xpic_next_);
    std::swap(xpic_previous_, xpic_next_);
    sign = -sign;
  }
  bins_.for_each_active_node(grid_, [&](int i) { v_star[i] = grid_.velocity[i] - v_star[i]; });
  mirror_into_ghosts(grid_, bins_, v_star);
}

// The measures of the state; at the end of a step, the same parallel region also clears the scattered
// fields of the nodes touched in the step for the next scatter (the measures read particles only).
template <int Dim>
void Simulation<Dim>::refresh_measures(bool clearing_touched_nodes) {
  const MeasureInputs inputs{material_.density, material_.viscosity, scene_.solver.bulk_viscosity * grid_.h,
                             material_.K, scene_.solver.wave_speed == WaveSpeedKind::initial_K};
  std::vector<Mat<Dim>>* stress = stress_with_measures_ ? &volume_stress_ : nullptr;
  const bool scalar = !grid_.scalar.empty();
  const auto clear_touched_nodes = [&] {
    if (!clearing_touched_nodes) return;
    bins_.for_each_own_active_node(grid_, [&](int i) {
      grid_.mass[i] = 0.0;
      grid_.momentum[i].setZero();
      grid_.force[i].setZero();
      if (scalar) grid_.scalar[i] = 0.0;
    });
  };
  measures_ = std::visit(
      [&](const auto& eos) {
        return measure_state(particles_, eos, inputs, gravity_, domain_size_, stress, bins_.particle_bounds(),
                             clear_touched_nodes);
      },
      eos_);
  volume_stress_current_ = stress_with_measures_;
}

template <int Dim>
std::uint64_t Simulation<Dim>::state_hash() const {
  return hash_state(particles_, clock_);
}

template <int Dim>
std::vector<double> Simulation<Dim>::particle_pressures() const {
  std::vector<double> pressures;
  particle_pressures(pressures);
  return pressures;
}

template <int Dim>
void Simulation<Dim>::particle_pressures(std::vector<double>& pressures) const {
  pressures.resize(particles_.size());
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(pressures.size());
  std::visit(
      [&](const auto& eos) {
#pragma omp parallel for schedule(static)
        for (std::ptrdiff_t p = 0; p < n; ++p) pressures[p] = eos.pressure(particles_.J[p]);
      },
      eos_);
}

template <class T>
std::size_t bytes_of(const std::vector<T>& array) {
  return array.capacity() * sizeof(T);
}

template <int Dim>
MemoryUse Simulation<Dim>::memory_use() const {
  MemoryUse use;
  const auto add = [&](const char*, const void*, std::size_t bytes) { use.particle_bytes += bytes; };
  particles_.for_each_array(add);
  particles_.for_each_observed_array(add);
  use.particle_bytes += bytes_of(volume_stress_) + bytes_of(pressure_) + bytes_of(smoothed_pressure_) +
                        bytes_of(xpic_particle_) + bins_.particle_bytes() +
                        (cell_averaged_J_ ? cell_averaged_J_->particle_bytes() : 0) +
                        (packing_correction_ ? packing_correction_->particle_bytes() : 0);
  use.grid_bytes = bytes_of(grid_.mass) + bytes_of(grid_.momentum) + bytes_of(grid_.force) +
                   bytes_of(grid_.velocity) + bytes_of(grid_.velocity_new) + bytes_of(grid_.velocity_aux) +
                   bytes_of(grid_.scalar) + bytes_of(xpic_previous_) + bytes_of(xpic_next_) +
                   (cell_averaged_J_ ? cell_averaged_J_->grid_bytes() : 0) +
                   (packing_correction_ ? packing_correction_->grid_bytes() : 0);
  return use;
}

}  // namespace ks
