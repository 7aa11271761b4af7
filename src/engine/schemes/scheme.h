#pragma once
// The stage list of the scene's integrator and scheme (solver.integrator, solver.scheme), built once from
// the solver's options.
#include "engine/schemes/implicit_pressure.h"
#include "engine/schemes/musl.h"
#include "engine/schemes/usf.h"
#include "engine/schemes/usl.h"

namespace ks {

template <int Dim>
StageList<Dim> scheme_stages(const Model<Dim>& model) {
  if (model.implicit()) return implicit_pressure_stages(model);
  switch (model.solver.scheme) {
    case SchemeKind::usf:
      return usf_stages(model);
    case SchemeKind::musl:
      return musl_stages(model);
    case SchemeKind::usl:
      break;
  }
  return usl_stages(model);
}

}  // namespace ks
