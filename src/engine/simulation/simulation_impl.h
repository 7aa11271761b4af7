#pragma once
// The definitions of Model<Dim> and Simulation<Dim>, instantiated once per dimension in simulation_2d.cpp
// and simulation_3d.cpp (two translation units, so the two builds run in parallel).
#include <cmath>
#include <stdexcept>

#include "engine/core/errors.h"
#include "engine/scene/scene_limits.h"
#include "engine/schemes/scheme.h"
#include "engine/simulation/simulation.h"
#include "engine/stages/measures.h"
#include "engine/stages/time_step.h"
#include "engine/state/seed_particles.h"
#include "engine/state/state_hash.h"
#include "engine/transfers/deformation_update.h"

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

// The scene's one fluid: bodies[0]'s, which every body has (engine/scene/scene_limits.h checks it).
inline const MaterialSpec& fluid_of(const Scene& scene) {
  return scene.materials.at(scene.bodies.front().material_index);
}

inline const Scene& of_dimension(const Scene& scene, int dimension) {
  if (scene.dimension != dimension)
    throw SceneError("domain.size", std::to_string(dimension) + " entries", std::to_string(scene.dimension));
  return scene;
}

}  // namespace detail

template <int Dim>
Model<Dim>::Model(const Scene& scene)
    : solver(detail::of_dimension(scene, Dim).solver),
      material(detail::fluid_of(scene)),
      end_time(scene.end_time),
      kernel(detail::make_kernel(scene.solver.kernel, scene.bodies.front().particles_per_cell)),
      eos(make_eos(material)),
      gravity(detail::to_vec<Dim>(scene.gravity)),
      domain_size(detail::to_vec<Dim>(scene.domain_size)),
      min_acceleration_mass(scene.solver.small_mass_fraction * material.density *
                            std::pow(scene.cell_size, Dim)),
      particles(seed_particles<Dim>(scene, material, eos, implicit())),
      grid(scene.cell_size, (domain_size / scene.cell_size).array().round().template cast<int>().matrix()),
      bins(grid) {
  const std::size_t n = particles.size();
  if (solver.transfer == TransferKind::apic) particles.affine.assign(n, Mat<Dim>::Zero());
  if (material.viscosity > 0.0 || solver.bulk_viscosity > 0.0)
    particles.velocity_gradient.assign(n, Mat<Dim>::Zero());
  if (solver.deformation != DeformationKind::J) {
    particles.deformation_gradient.resize(n);
    for (std::size_t p = 0; p < n; ++p)
      particles.deformation_gradient[p] = isotropic_deformation_gradient<Dim>(particles.J[p]);
  }
  volume_stress.resize(n);
  // USF forms the stress after its own deformation update, pressure smoothing from the smoothed pressure;
  // the others take it as the step finds the state, which the measures have just evaluated.
  measures_form_stress =
      solver.scheme != SchemeKind::usf && solver.stabilization != StabilizationKind::pressure_smoothing;
  pressure_in_stress = !implicit();
  const bool needs_aux = solver.scheme == SchemeKind::musl || solver.transfer == TransferKind::blend ||
                         solver.transfer == TransferKind::xpic;
  if (needs_aux) grid.velocity_aux.assign(grid.node_count(), Vec<Dim>::Zero());
  if (solver.stabilization == StabilizationKind::pressure_smoothing) {
    grid.scalar.assign(grid.node_count(), 0.0);
    pressure.resize(n);
    smoothed_pressure.resize(n);
  }
  if (solver.stabilization == StabilizationKind::cell_J)
    cell_averaged_J = std::make_unique<CellAveragedJ<Dim>>(grid);
  if (solver.packing_correction > 0.0)
    packing_correction =
        std::make_unique<PackingCorrection<Dim>>(grid, solver.packing_correction, solver.packing_fill_gaps);
  if (implicit())
    pressure_fields = std::make_unique<PressureFields<Dim>>(grid.h, grid.cells, grid.node_count());
  if (solver.transfer == TransferKind::xpic && solver.xpic_order > 1) {
    xpic_particle.resize(n);
    xpic_previous.assign(grid.node_count(), Vec<Dim>::Zero());
    xpic_next.assign(grid.node_count(), Vec<Dim>::Zero());
  }
}

template <int Dim>
Simulation<Dim>::Simulation(const Scene& scene)
    : scene_(scene), model_(scene), stages_(scheme_stages(model_)) {
  refresh_measures(model_);
  check_first_time_step(scene, time_step_for_next());
  plan();
}

template <int Dim>
void Simulation<Dim>::plan() {
  executor_.plan(stages_, [&](StepPoint point) { return observer_ && observer_->watches(point); });
}

template <int Dim>
void Simulation<Dim>::set_observer(StageObserver<Dim>* observer, const ObservedFields& fields) {
  observer_ = observer;
  Particles<Dim>& particles = model_.particles;
  const std::size_t n = particles.size();
  if (fields.deformation_gradient && particles.deformation_gradient.empty() &&
      particles.observed_deformation_gradient.empty()) {
    particles.observed_deformation_gradient.resize(n);
    for (std::size_t p = 0; p < n; ++p)
      particles.observed_deformation_gradient[p] = isotropic_deformation_gradient<Dim>(particles.J[p]);
  }
  if (fields.velocity_gradient && particles.velocity_gradient.empty())
    particles.observed_velocity_gradient.assign(n, Mat<Dim>::Zero());
  plan();
}

template <int Dim>
void Simulation<Dim>::step() {
  model_.state_digested = false;
  executor_.step(model_, model_.clock.step, [&](StepPoint point) { observer_->at_point(point, *this); });
}

template <int Dim>
double Simulation<Dim>::time_step_for_next() const {
  return ks::time_step_for_next(model_);
}

template <int Dim>
std::string Simulation<Dim>::misfit(const Particles<Dim>& particles) const {
  const Particles<Dim>& own = model_.particles;
  if (particles.size() != own.size())
    return std::to_string(particles.size()) + " particles where this scene has " + std::to_string(own.size());
  const bool same_arrays = particles.affine.empty() == own.affine.empty() &&
                           particles.pressure.empty() == own.pressure.empty() &&
                           particles.velocity_gradient.empty() == own.velocity_gradient.empty() &&
                           particles.deformation_gradient.empty() == own.deformation_gradient.empty();
  return same_arrays ? "" : "another set of particle arrays than this scene's solver keeps";
}

template <int Dim>
void Simulation<Dim>::restore(Particles<Dim> particles, const Clock& clock, double dissipated_energy,
                              std::uint64_t resorts) {
  if (const std::string why = misfit(particles); !why.empty()) throw std::invalid_argument("restore: " + why);
  model_.particles = std::move(particles);
  model_.clock = clock;
  model_.dissipated_energy = dissipated_energy;
  model_.resorts = resorts;
  model_.state_digested = false;
  refresh_measures(model_);
}

template <int Dim>
std::vector<std::string> Simulation<Dim>::conform(Particles<Dim>& particles) const {
  std::vector<std::string> changes;
  const std::size_t n = particles.size();
  const Particles<Dim>& own = model_.particles;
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
  match(particles.affine, nullptr, !own.affine.empty(), "affine", "zero (the PIC-like state)",
        [](std::size_t) { return Mat<Dim>::Zero(); });
  match(particles.velocity_gradient, &particles.observed_velocity_gradient, !own.velocity_gradient.empty(),
        "velocity_gradient", "zero", [](std::size_t) { return Mat<Dim>::Zero(); });
  if (own.pressure.empty() != particles.pressure.empty()) {  // to or from the implicit integrator
    if (own.pressure.empty()) {
      particles.pressure.clear();
      changes.push_back("pressure: dropped");
    } else {
      eos_pressures(model_.eos, particles.J, particles.pressure);
      changes.push_back("pressure: added, P(J)");
    }
  }
  match(particles.deformation_gradient, &particles.observed_deformation_gradient,
        !own.deformation_gradient.empty(), "deformation_gradient", "J^(1/d) I",
        [&](std::size_t p) { return isotropic_deformation_gradient<Dim>(particles.J[p]); });
  return changes;
}

template <int Dim>
std::uint64_t Simulation<Dim>::state_hash() const {
  if (model_.state_digested) return model_.state_digests.combine(model_.clock);
  return hash_state(model_.particles, model_.clock);
}

template <int Dim>
std::vector<double> Simulation<Dim>::particle_pressures() const {
  std::vector<double> pressures;
  particle_pressures(pressures);
  return pressures;
}

template <int Dim>
void Simulation<Dim>::particle_pressures(std::vector<double>& pressures) const {
  const Particles<Dim>& particles = model_.particles;
  if (!particles.pressure.empty()) {  // the implicit integrator's, from its solve
    pressures = particles.pressure;
    return;
  }
  eos_pressures(model_.eos, particles.J, pressures);
}

template <class T>
std::size_t bytes_of(const std::vector<T>& array) {
  return array.capacity() * sizeof(T);
}

template <int Dim>
MemoryUse Simulation<Dim>::memory_use() const {
  const Model<Dim>& m = model_;
  const Grid<Dim>& grid = m.grid;
  MemoryUse use;
  const auto add = [&](const char*, const void*, std::size_t bytes) { use.particle_bytes += bytes; };
  m.particles.for_each_array(add);
  m.particles.for_each_observed_array(add);
  use.particle_bytes += bytes_of(m.volume_stress) + bytes_of(m.pressure) + bytes_of(m.smoothed_pressure) +
                        bytes_of(m.xpic_particle) + m.bins.particle_bytes() +
                        (m.cell_averaged_J ? m.cell_averaged_J->particle_bytes() : 0) +
                        (m.packing_correction ? m.packing_correction->particle_bytes() : 0);
  use.grid_bytes = bytes_of(grid.mass) + bytes_of(grid.momentum) + bytes_of(grid.force) +
                   bytes_of(grid.velocity) + bytes_of(grid.velocity_new) + bytes_of(grid.velocity_aux) +
                   bytes_of(grid.scalar) + bytes_of(m.xpic_previous) + bytes_of(m.xpic_next) +
                   (m.cell_averaged_J ? m.cell_averaged_J->grid_bytes() : 0) +
                   (m.packing_correction ? m.packing_correction->grid_bytes() : 0) +
                   (m.pressure_fields ? m.pressure_fields->bytes() : 0);
  return use;
}

}  // namespace ks
