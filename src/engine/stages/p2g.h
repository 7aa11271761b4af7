#pragma once
// P2G: mass, momentum and force scattered from the particles to the nodes (engine/transfers/p2g.h; APIC's
// affine momentum m_p C_p (x_i - x_p) when solver.transfer is apic; MLS-MPM's force when solver.force is
// mls), then the walls' mirror images' share folded onto the domain (engine/boundary/symmetry_planes.h), so
// that every node holds all its contributions. A team stage: the coloured scatter, a barrier, the fold.
// Gravity is a particle force m_p g like the stress's (BodyForce::scattered), so its images fold with the
// normal component negated, as the stress's do: the explicit schemes' balance of the two holds up to the
// walls. The implicit integrator, whose pressure acts on the walls' faces without images, adds gravity at
// the nodes instead (BodyForce::at_nodes, stages/grid_update.h).
#include <string>
#include <tuple>

#include "engine/boundary/symmetry_planes.h"
#include "engine/schemes/stage_list.h"
#include "engine/simulation/model.h"
#include "engine/transfers/p2g.h"

namespace ks {

enum class BodyForce { scattered, at_nodes };

template <int Dim, P2GFields Fields>
class P2G final : public TeamStage<Dim> {
 public:
  // `force`: the force form the scene's solver asks for, which only names the stage (the scatter reads
  // model.solver.force).
  explicit P2G(ForceKind force = ForceKind::gradient, BodyForce body_force = BodyForce::scattered)
      : TeamStage<Dim>(name(force, body_force), Touches::both), body_force_(body_force) {}

  void prepare(Model<Dim>& model) override { pass_ = model.bins.begin_colored_pass(); }
  void team(Model<Dim>& model, TeamBarrier& barrier) override {
    const Vec<Dim> gravity = body_force_ == BodyForce::scattered ? model.gravity : Vec<Dim>::Zero();
    std::visit(
        [&](const auto& kernel) {
          using Kernel = std::decay_t<decltype(kernel)>;
          // MLS-MPM (only with APIC and the B-splines: the scene is refused otherwise).
          if constexpr (Fields.force && constant_inertia<Kernel>) {
            if (model.solver.force == ForceKind::mls) {
              p2g_by_team<Dim, Kernel, Fields.momentum, Fields, ForceKind::mls>(
                  kernel, model.particles, model.volume_stress, gravity, model.bins, model.grid, pass_);
              return;
            }
          }
          if (Fields.momentum && model.solver.transfer == TransferKind::apic)
            p2g_by_team<Dim, Kernel, Fields.momentum, Fields>(kernel, model.particles, model.volume_stress,
                                                              gravity, model.bins, model.grid, pass_);
          else
            p2g_by_team<Dim, Kernel, false, Fields>(kernel, model.particles, model.volume_stress, gravity,
                                                    model.bins, model.grid, pass_);
        },
        model.kernel);
    barrier.wait();
    Grid<Dim>& grid = model.grid;
    std::apply([&](auto&... fields) { fold_into_domain_by_team(grid, model.bins, barrier, fields...); },
               std::tuple_cat(tie_if<Fields.mass>(grid.mass), tie_if<Fields.momentum>(grid.momentum),
                              tie_if<Fields.force>(grid.force)));
  }

 private:
  static std::string name(ForceKind force_kind, BodyForce body_force) {
    std::string fields;
    std::string force = body_force == BodyForce::at_nodes ? "stress force" : "force";
    if (force_kind == ForceKind::mls) force = "MLS-MPM " + force;
    for (const auto& [on, field] : {std::pair{Fields.mass, "mass"}, std::pair{Fields.momentum, "momentum"},
                                    std::pair{Fields.force, force.c_str()}})
      if (on) fields += std::string(fields.empty() ? "" : ", ") + field;
    return "p2g (" + fields + ")";
  }
  // std::tie(x) when Take, else an empty tuple: a compile-time selection of the fields to fold.
  template <bool Take, class T>
  static auto tie_if(T& x) {
    if constexpr (Take)
      return std::tie(x);
    else
      return std::tuple<>();
  }

  BodyForce body_force_;
  std::uint32_t pass_ = 0;
};

}  // namespace ks
