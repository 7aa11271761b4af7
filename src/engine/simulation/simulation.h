#pragma once
// Simulation<Dim>: the state of one run (particles, grid, clock) and the explicit step that advances it.
// The step reads top-down as the algorithm (simulation.cpp, Simulation::advance); each stage is one call
// into transfers/, boundary/ or stepper/, chosen once per stage from the scene's solver block.
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "engine/executor/team_barrier.h"
#include "engine/kernels/stencil.h"
#include "engine/materials/fluid.h"
#include "engine/scene/scene.h"
#include "engine/state/clock.h"
#include "engine/state/grid.h"
#include "engine/state/particles.h"
#include "engine/stages/cell_averaged_j.h"
#include "engine/stages/packing_correction.h"
#include "engine/executor/particle_bins.h"
#include "engine/simulation/stage_observer.h"
#include "engine/stages/measures.h"
#include "engine/transfers/g2p.h"
#include "engine/transfers/p2g.h"

namespace ks {

// Bytes held for the particles (state and per-particle work arrays) and for the grid.
struct MemoryUse {
  std::size_t particle_bytes = 0, grid_bytes = 0;
};

template <int Dim>
class Simulation {
 public:
  explicit Simulation(const Scene& scene);

  // Shows the run to `observer` at every stage boundary from the next step on (nullptr: no one), and
  // computes the fields it asks for. The observer must outlive the simulation's steps.
  void set_observer(StageObserver<Dim>* observer, const ObservedFields& fields);

  // One explicit step of size time_step_for_next(); then the state measures are refreshed.
  void step();
  // The step the next call to step() will take: fixed, or CFL h / max signal speed (and the viscous
  // limit), cut so as to land on the end time (the last two steps share what is left of less than two).
  double time_step_for_next() const;
  // Whether the last step was cut to land on the end time: the state is then off the path a run with a
  // later end time takes.
  bool last_step_cut_for_end_time() const { return cut_for_end_time_; }
  bool reached_end_time() const { return clock_.time >= scene_.end_time * (1.0 - 1e-12); }

  const Scene& scene() const { return scene_; }
  const Particles<Dim>& particles() const { return particles_; }
  const Grid<Dim>& grid() const { return grid_; }
  const Clock& clock() const { return clock_; }
  const StateMeasures& measures() const { return measures_; }
  // How many times the particle arrays have been re-sorted: observers that keep arrays in particle order
  // re-sort theirs when it changes (through the ids).
  std::uint64_t resorts() const { return resorts_; }
  // The step in progress (inside step()), else the last one taken.
  double step_dt() const { return step_dt_; }
  // F of every particle: the scheme's own, or the observed one (set_observer); empty when neither.
  const std::vector<Mat<Dim>>& deformation_gradient() const {
    return particles_.deformation_gradient.empty() ? particles_.observed_deformation_gradient
                                                   : particles_.deformation_gradient;
  }
  // L of the last update of every particle: kept for viscosity, or observed; empty when neither.
  const std::vector<Mat<Dim>>& velocity_gradient() const {
    return particles_.velocity_gradient.empty() ? particles_.observed_velocity_gradient
                                                : particles_.velocity_gradient;
  }
  // V_p sigma_p, what each particle put into this step's nodal forces (valid from after_p2g to after_g2p).
  const std::vector<Mat<Dim>>& volume_stress() const { return volume_stress_; }
  // The pressure that stress used where it is not P(J): the nodal-smoothed one (empty otherwise).
  const std::vector<double>& smoothed_pressures() const { return smoothed_pressure_; }
  const AnyKernel& kernel() const { return kernel_; }
  // The node box that particles touched this step (valid from after_p2g to after_g2p).
  const NodeRange<Dim>& active_nodes() const { return bins_.active_range(); }
  // rho0 h^d: the mass of a cell full of the fluid at rest.
  double full_cell_mass() const { return material_.density * std::pow(grid_.h, Dim); }
  // Nodes lighter than this get no acceleration (solver.small_mass_fraction of a full cell).
  double min_acceleration_mass() const { return min_acceleration_mass_; }
  const Vec<Dim>& gravity() const { return gravity_; }
  const Vec<Dim>& domain_size() const { return domain_size_; }
  double dissipated_energy() const { return dissipated_energy_; }
  // dt times the true (tangent-modulus) signal speed over h, for the last step, whatever the dt rule.
  double effective_cfl() const { return effective_cfl_; }
  // xxHash3 over every particle array and the clock (ARCHITECTURE.md, "State hash").
  std::uint64_t state_hash() const;
  // P(J) of every particle, Pa.
  std::vector<double> particle_pressures() const;
  void particle_pressures(std::vector<double>& pressures) const;
  // Write access for tools that set a state up (restoring a checkpoint, a test's perturbation);
  // observers only ever get the const simulation. The next step forms its stresses from what they set.
  Particles<Dim>& mutable_particles() {
    volume_stress_current_ = false;
    return particles_;
  }
  // Puts the run back in a state it had (a checkpoint): particles, clock, the dissipated energy and the
  // re-sort count; the measures are recomputed from them. The particles must be this scene's.
  void restore(Particles<Dim> particles, const Clock& clock, double dissipated_energy, std::uint64_t resorts);
  // Gives a state of another variant the optional arrays this scene's solver keeps, so that it can be
  // restored (a what-if replay): a missing L or F is taken from the observed one when probes tracked it,
  // else L starts at zero (the first step's viscous stress is zero) and F at J^(1/d) I (the fluid is
  // isotropic); APIC's affine matrix starts at zero (the PIC-like state); arrays this solver does not
  // keep are dropped. Returns what it changed, one line each.
  std::vector<std::string> conform(Particles<Dim>& particles) const;
  const MaterialSpec& material() const { return material_; }
  const AnyEos& eos() const { return eos_; }  // the material's, chosen once per run
  MemoryUse memory_use() const;

 private:
  double regular_time_step() const;  // fixed, or from the CFL and viscous limits, before the end-time cut
  template <class Kernel>
  void advance(const Kernel& kernel, double dt);
  template <P2GFields Fields, class Kernel, class AfterFold = NoTeamJob>
  void scatter(const Kernel& kernel, AfterFold&& after_fold = {});
  template <class Kernel, class AfterFold>
  void scatter_mass_momentum_and_force(const Kernel& kernel, AfterFold&& after_fold);
  template <class Kernel>
  void smooth_pressure(const Kernel& kernel);
  void compute_volume_stress();
  void compute_grid_velocity();
  void apply_grid_forces(double dt);
  void compute_grid_velocity_and_apply_forces_by_team(double dt, TeamBarrier& barrier);
  template <class Kernel>
  G2PFields<Dim> transfer_fields(const Kernel& kernel);
  template <class Kernel>
  void apply_xpic(const Kernel& kernel);
  void attach_deformation_outputs(G2PFields<Dim>& fields);
  void notify(Stage stage) {
    if (observer_) observer_->at_stage(stage, *this);
  }
  void refresh_measures(bool clearing_touched_nodes = false);

  Scene scene_;
  MaterialSpec material_;
  AnyKernel kernel_;
  AnyEos eos_;
  Vec<Dim> gravity_, domain_size_;
  double min_acceleration_mass_ = 0.0;  // kg, small_mass_fraction of a full cell's rho0 h^d

  Particles<Dim> particles_;
  Grid<Dim> grid_;
  Clock clock_;
  ParticleBins<Dim> bins_;
  std::unique_ptr<CellAveragedJ<Dim>> cell_averaged_J_;
  std::unique_ptr<PackingCorrection<Dim>> packing_correction_;

  // Per-step work arrays (not state: derived from the state at the start of each step).
  std::vector<Mat<Dim>> volume_stress_;  // V_p sigma_p
  bool stress_with_measures_ = false;    // whether the measures' pass forms V_p sigma_p for the next step
  bool volume_stress_current_ = false;   // whether volume_stress_ is that of the particles as they are
  std::vector<double> pressure_, smoothed_pressure_;
  std::vector<Vec<Dim>> xpic_particle_, xpic_previous_, xpic_next_;

  StateMeasures measures_;
  double dissipated_energy_ = 0.0;
  double effective_cfl_ = 0.0;
  bool cut_for_end_time_ = false;
  double step_dt_ = 0.0;
  std::uint64_t resorts_ = 0;
  StageObserver<Dim>* observer_ = nullptr;
};

extern template class Simulation<2>;
extern template class Simulation<3>;

}  // namespace ks
