#pragma once
// G2P: the particles take their update from the grid (engine/transfers/g2p.h): the velocity by the
// solver's transfer (PIC, the FLIP family with the grid field it subtracts, APIC with its affine matrix),
// the position x_p += dt sum_i w_ip v_i^{n+1}, and, when the scheme deforms the particles in the same
// gather, the deformation update (engine/transfers/deformation_update.h) from the grid velocity it names,
// with MLS-MPM's velocity gradient when solver.force is mls.
// The transfer and deformation rules are chosen once per stage (compile-time instantiations).
#include <string>
#include <type_traits>
#include <vector>

#include "engine/simulation/model.h"
#include "engine/transfers/g2p.h"

namespace ks {

// The grid velocity a deformation update takes its gradient from: v^n (USF's, before the stress), v^{n+1}
// (USL's) or MUSL's remap of the updated particle momenta.
enum class GridVelocity { start_of_step, updated, remapped };

inline const char* to_string(GridVelocity velocity) {
  switch (velocity) {
    case GridVelocity::start_of_step:
      return "v^n";
    case GridVelocity::updated:
      return "v^{n+1}";
    case GridVelocity::remapped:
      return "the remapped v";
  }
  return "";
}

namespace detail {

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

// Calls f(rule constant, deformation constant) with compile-time values of the runtime choices; only the
// choices a G2P stage uses are dispatched, so unused combinations are never instantiated.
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

template <int Dim>
const std::vector<Vec<Dim>>& grid_velocity_field(const Grid<Dim>& grid, GridVelocity velocity) {
  switch (velocity) {
    case GridVelocity::start_of_step:
      return grid.velocity;
    case GridVelocity::updated:
      return grid.velocity_new;
    case GridVelocity::remapped:
      return grid.velocity_aux;
  }
  return grid.velocity_new;
}

}  // namespace detail

// What a G2P of `Parts` reads (transfers/g2p.h): v^{n+1}; for the FLIP family the grid field d it subtracts
// and the weight a (FLIP: v^n, 1; blend: a v^n, a; XPIC: v^n - v*, 0; stages/flip_blend.h and
// stages/xpic.h form the last two); the deforming velocity; where L and the observed F go.
template <int Dim, G2PParts Parts>
G2PFields<Dim> g2p_fields(Model<Dim>& model, GridVelocity deforming) {
  Grid<Dim>& grid = model.grid;
  Particles<Dim>& particles = model.particles;
  G2PFields<Dim> fields;
  fields.motion = &grid.velocity_new;
  fields.particle_bounds = model.bins.particle_bounds();
  if (Parts.deformation) fields.deformation = &detail::grid_velocity_field(grid, deforming);
  if (!particles.velocity_gradient.empty())
    fields.velocity_gradient = &particles.velocity_gradient;
  else if (!particles.observed_velocity_gradient.empty())
    fields.velocity_gradient = &particles.observed_velocity_gradient;
  if (!particles.observed_deformation_gradient.empty())
    fields.observed_F = &particles.observed_deformation_gradient;
  switch (model.solver.transfer) {
    case TransferKind::flip:
      fields.subtract = &grid.velocity;
      break;
    case TransferKind::blend:
      fields.subtract = &grid.velocity_aux;
      fields.flip_weight = model.solver.flip_fraction;
      break;
    case TransferKind::xpic:
      fields.subtract = &grid.velocity_aux;
      fields.flip_weight = 0.0;
      break;
    default:
      break;
  }
  return fields;
}

// The stage: the parts `Parts` names, the deformation (when it is one of them) with `deforming`.
template <int Dim, G2PParts Parts>
void g2p(Model<Dim>& model, GridVelocity deforming) {
  const G2PFields<Dim> fields = g2p_fields<Dim, Parts>(model, deforming);
  const VelocityRule rule = detail::velocity_rule(model.solver.transfer);
  std::visit(
      [&](const auto& kernel) {
        using Kernel = std::decay_t<decltype(kernel)>;
        // MLS-MPM's velocity gradient (only with APIC and the B-splines: the scene is refused otherwise).
        if constexpr (Parts.deformation && constant_inertia<Kernel>) {
          if (model.solver.force == ForceKind::mls) {
            detail::with_g2p_rules<false, true>(rule, model.solver.deformation, [&](auto, auto d) {
              g2p<Dim, Kernel, VelocityRule::apic, decltype(d)::value, Parts, ForceKind::mls>(
                  kernel, fields, model.dt, model.grid, model.particles);
            });
            return;
          }
        }
        detail::with_g2p_rules<Parts.velocity, Parts.deformation>(
            rule, model.solver.deformation, [&](auto r, auto d) {
              g2p<Dim, Kernel, decltype(r)::value, decltype(d)::value, Parts>(kernel, fields, model.dt,
                                                                              model.grid, model.particles);
            });
      },
      model.kernel);
}

// What a deformation stage's name adds when the velocity gradient is MLS-MPM's (solver.force mls).
inline const char* gradient_note(ForceKind force) {
  return force == ForceKind::mls ? " (MLS-MPM's gradient)" : "";
}

// The stage's name: its parts, and the velocity field the deformation takes its gradient from.
template <G2PParts Parts>
std::string g2p_name(GridVelocity deforming, ForceKind force) {
  std::string parts;
  if (Parts.velocity) parts += "velocity";
  if (Parts.position) parts += std::string(parts.empty() ? "" : ", ") + "position";
  std::string name = parts.empty() ? "" : "g2p (" + parts + ")";
  if (Parts.deformation) {
    name += std::string(name.empty() ? "" : " and ") + "deformation update with " + to_string(deforming) +
            gradient_note(force);
  }
  return name;
}

}  // namespace ks
