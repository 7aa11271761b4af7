#pragma once
// A barotropic fluid: sigma = -P(J) I + s(grad v), the EOS chosen once per run (a variant, never a
// per-particle branch). Scene: materials.NAME.{density, eos, K, gamma, C, viscosity}.
#include <variant>

#include "materials/bulk_viscosity.h"
#include "materials/newtonian_viscosity.h"
#include "materials/power_law_eos.h"
#include "materials/tait_eos.h"
#include "scene/scene.h"

namespace ks {

using AnyEos = std::variant<PowerLawEos, TaitEos>;

inline AnyEos make_eos(const MaterialSpec& spec) {
  if (spec.eos == EosKind::tait) return TaitEos(spec.K, spec.C);
  return PowerLawEos(spec.K, spec.gamma);
}

}  // namespace ks
