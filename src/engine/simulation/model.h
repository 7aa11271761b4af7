#pragma once
// Model<Dim>: everything the stages of a step read and write. The run's constants, chosen once from the
// scene (the material, its EOS, the kernel, gravity); the state (particles, grid, clock), which the state
// hash and the checkpoints cover; the step in progress (dt, the measures of the state it starts from); and
// the work arrays of the stages the scene's solver asks for, allocated only then.
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "engine/executor/particle_bins.h"
#include "engine/kernels/stencil.h"
#include "engine/materials/fluid.h"
#include "engine/pressure/pressure_fields.h"
#include "engine/scene/scene.h"
#include "engine/stages/cell_averaged_j.h"
#include "engine/stages/packing_correction.h"
#include "engine/state/clock.h"
#include "engine/state/grid.h"
#include "engine/state/particles.h"
#include "engine/state/state_measures.h"

namespace ks {

template <int Dim>
struct Model {
  explicit Model(const Scene& scene);

  // The run's constants.
  SolverSpec solver;
  MaterialSpec material;
  double end_time = 0.0;
  AnyKernel kernel;
  AnyEos eos;
  Vec<Dim> gravity, domain_size;
  double min_acceleration_mass = 0.0;  // kg: solver.small_mass_fraction of a full cell's rho0 h^d

  // The state.
  Particles<Dim> particles;
  Grid<Dim> grid;
  Clock clock;
  double dissipated_energy = 0.0;  // J per m in 2D: sum over the steps of dt times the dissipation rate
  std::uint64_t resorts = 0;       // how many times the particle arrays were re-sorted by tile

  // The step in progress (from the time step stage on), else the last one taken.
  double dt = 0.0;
  bool cut_for_end_time = false;  // dt was cut to land on the end time
  double effective_cfl = 0.0;     // dt times the tangent signal speed over h (the acoustic CFL number)
  double flow_cfl = 0.0;          // dt max |v| / h
  double gravity_wave_cfl = 0.0;  // dt sqrt(|g| D) / h, D the highest particle's height (measures.max_height)
  StateMeasures measures;         // of the state the step starts from, until the measures stage
  // The state hash's block digests, taken by the measures stage every `state_digest_interval` steps
  // (0: never); `state_digested` while they are those of the particles as they are.
  StateHashTree<Dim> state_digests;
  std::int64_t state_digest_interval = 0;
  bool state_digested = false;

  // The step's work: the particles binned by tile (the executor's partition of the work, and the node
  // tiles touched), and V_p sigma_p with whether it is that of the particles as they are. The measures
  // stage forms it for the next step when the scheme's stress is that of the state a step starts from.
  ParticleBins<Dim> bins;
  std::vector<Mat<Dim>> volume_stress;
  bool volume_stress_current = false;
  bool measures_form_stress = false;
  bool pressure_in_stress = true;  // false for the implicit integrator, whose pressure comes from its solve

  // Only when the solver asks for them: the pressures of nodal pressure smoothing, XPIC(m)'s fields for
  // m > 1, the cell-averaged J and the packing correction.
  std::vector<double> pressure, smoothed_pressure;
  std::vector<Vec<Dim>> xpic_particle, xpic_previous, xpic_next;
  std::unique_ptr<CellAveragedJ<Dim>> cell_averaged_J;
  std::unique_ptr<PackingCorrection<Dim>> packing_correction;
  // The implicit integrator's cell and face fields (engine/pressure/pressure_fields.h).
  std::unique_ptr<PressureFields<Dim>> pressure_fields;

  // Why the step failed to do what it must (a pressure solve that did not converge), empty when it did
  // not: the run ends there.
  std::string failure;

  bool implicit() const { return solver.integrator == IntegratorKind::implicit_pressure; }

  double full_cell_mass() const { return material.density * std::pow(grid.h, Dim); }  // rho0 h^d
};

}  // namespace ks
