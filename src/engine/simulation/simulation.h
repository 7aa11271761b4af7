#pragma once
// Simulation<Dim>: one run of a scene. It holds the model (engine/simulation/model.h: the state and the
// stages' work arrays), the scheme's stage list (engine/schemes/scheme.h), which is the algorithm a step
// follows, and the executor that runs the list (engine/executor/executor.h), showing the observers the
// run at the list's points. Instantiated in simulation_2d.cpp and simulation_3d.cpp.
#include <cstdint>
#include <string>
#include <vector>

#include "engine/executor/executor.h"
#include "engine/schemes/stage_list.h"
#include "engine/simulation/model.h"
#include "engine/simulation/stage_observer.h"

namespace ks {

// Bytes held for the particles (state and per-particle work arrays) and for the grid.
struct MemoryUse {
  std::size_t particle_bytes = 0, grid_bytes = 0;
};

template <int Dim>
class Simulation {
 public:
  explicit Simulation(const Scene& scene);

  // Shows the run to `observer` at the points it watches from the next step on (nullptr: no one), and
  // computes the fields it asks for. The observer must outlive the simulation's steps.
  void set_observer(StageObserver<Dim>* observer, const ObservedFields& fields);

  // One step of the scheme's stage list, of size time_step_for_next().
  void step();
  // The stage list a step follows: each stage's name, and the points as "[after_g2p]".
  std::vector<std::string> stage_names() const { return stages_.names(); }
  // How the executor runs it for the observer set now (Executor::describe).
  std::vector<std::string> execution_plan() const { return executor_.describe(); }

  // The step the next call to step() will take: fixed, or CFL h / max signal speed (and the viscous
  // limit), cut so as to land on the end time (the last two steps share what is left of less than two).
  double time_step_for_next() const;
  // Whether the last step was cut to land on the end time: the state is then off the path a run with a
  // later end time takes.
  bool last_step_cut_for_end_time() const { return model_.cut_for_end_time; }
  bool reached_end_time() const { return model_.clock.time >= scene_.end_time * (1.0 - 1e-12); }

  const Scene& scene() const { return scene_; }
  const Model<Dim>& model() const { return model_; }
  const Particles<Dim>& particles() const { return model_.particles; }
  const Grid<Dim>& grid() const { return model_.grid; }
  const Clock& clock() const { return model_.clock; }
  const StateMeasures& measures() const { return model_.measures; }
  // How many times the particle arrays have been re-sorted: observers that keep arrays in particle order
  // re-sort theirs when it changes (through the ids).
  std::uint64_t resorts() const { return model_.resorts; }
  // The step in progress (inside step()), else the last one taken.
  double step_dt() const { return model_.dt; }
  // F of every particle: the scheme's own, or the observed one (set_observer); empty when neither.
  const std::vector<Mat<Dim>>& deformation_gradient() const {
    const Particles<Dim>& p = model_.particles;
    return p.deformation_gradient.empty() ? p.observed_deformation_gradient : p.deformation_gradient;
  }
  // L of the last update of every particle: kept for viscosity, or observed; empty when neither.
  const std::vector<Mat<Dim>>& velocity_gradient() const {
    const Particles<Dim>& p = model_.particles;
    return p.velocity_gradient.empty() ? p.observed_velocity_gradient : p.velocity_gradient;
  }
  // V_p sigma_p, what each particle put into this step's nodal forces (valid from after_p2g to after_g2p).
  const std::vector<Mat<Dim>>& volume_stress() const { return model_.volume_stress; }
  // The pressure that stress used where it is not P(J): the nodal-smoothed one (empty otherwise).
  const std::vector<double>& smoothed_pressures() const { return model_.smoothed_pressure; }
  const AnyKernel& kernel() const { return model_.kernel; }
  // The node box that particles touched this step (valid from after_p2g to after_g2p).
  const NodeRange<Dim>& active_nodes() const { return model_.bins.active_range(); }
  // The node tiles particles touched this step (valid from after_p2g to after_g2p; the nodes outside them
  // hold no mass): how many, and f(k, lo, hi) for each, in a parallel region of its own, each tile by the
  // thread whose share of the step's work holds it (engine/executor/particle_bins.h): k its place among
  // them (the same for any thread count), [lo, hi) its nodes, ghosts included.
  std::size_t touched_node_tiles() const { return model_.bins.active_node_tile_count(); }
  template <class F>
  void for_each_touched_node_tile(F&& f) const {
    model_.bins.for_each_active_node_tile(model_.grid, f);
  }
  // rho0 h^d: the mass of a cell full of the fluid at rest.
  double full_cell_mass() const { return model_.full_cell_mass(); }
  // Nodes lighter than this get no acceleration (solver.small_mass_fraction of a full cell).
  double min_acceleration_mass() const { return model_.min_acceleration_mass; }
  const Vec<Dim>& gravity() const { return model_.gravity; }
  const Vec<Dim>& domain_size() const { return model_.domain_size; }
  double dissipated_energy() const { return model_.dissipated_energy; }
  // dt times the true (tangent-modulus) signal speed over h, for the last step, whatever the dt rule.
  double effective_cfl() const { return model_.effective_cfl; }
  // xxHash3 over every particle array and the clock (engine/state/state_hash.h).
  std::uint64_t state_hash() const;
  // Every `steps` steps (0: never) the measures stage digests the state's hash blocks as it passes them,
  // so that state_hash() after those steps only combines the digests (the same hash, without a second
  // pass over the particles). A run sets its series interval.
  void digest_state_every(std::int64_t steps) { model_.state_digest_interval = steps; }
  // The pressure of every particle, Pa: P(J), or the implicit integrator's from its solve.
  std::vector<double> particle_pressures() const;
  void particle_pressures(std::vector<double>& pressures) const;
  // Write access for tools that set a state up (a test's perturbation); observers only ever get the const
  // simulation. The next step forms its stresses from what they set.
  Particles<Dim>& mutable_particles() {
    model_.volume_stress_current = false;
    model_.state_digested = false;
    return model_.particles;
  }
  // Puts the run back in a state it had (a checkpoint): particles, clock, the dissipated energy and the
  // re-sort count; the measures are recomputed from them. The particles must be this scene's: as many,
  // with the arrays this solver keeps (std::invalid_argument otherwise; fits() tells beforehand).
  void restore(Particles<Dim> particles, const Clock& clock, double dissipated_energy, std::uint64_t resorts);
  // Why `particles` cannot be restored into this run (empty when they can).
  std::string misfit(const Particles<Dim>& particles) const;
  // Gives a state of another variant the optional arrays this scene's solver keeps, so that it can be
  // restored (a what-if replay): a missing L or F is taken from the observed one when probes tracked it,
  // else L starts at zero (the first step's viscous stress is zero) and F at J^(1/d) I (the fluid is
  // isotropic); APIC's affine matrix starts at zero (the PIC-like state); arrays this solver does not
  // keep are dropped. Returns what it changed, one line each.
  std::vector<std::string> conform(Particles<Dim>& particles) const;
  const MaterialSpec& material() const { return model_.material; }
  const AnyEos& eos() const { return model_.eos; }  // the material's, chosen once per run
  MemoryUse memory_use() const;
  // Why the last step failed (a pressure solve that did not converge); empty when it did not.
  const std::string& failure() const { return model_.failure; }

 private:
  void plan();  // the executor's runs for the observer's points

  Scene scene_;
  Model<Dim> model_;
  StageList<Dim> stages_;
  Executor<Dim> executor_;
  StageObserver<Dim>* observer_ = nullptr;
};

extern template class Simulation<2>;
extern template class Simulation<3>;

}  // namespace ks
